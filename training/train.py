#!/usr/bin/env python3
"""Trains the one-class `amussel` SSDLite detector (width-reduced MobileNetV2 backbone) from
scratch on datasets written by `lagoon dataset`, and exports it to ONNX.

The exported graph takes `image` [1, 3, S, S] (the raw frame's region of interest, resized to
S x S, RGB or IR replicated to three channels, (x/255 - mean)/std) and returns `scores` [1, A]
(sigmoid) and `deltas` [1, A, 4] (SSD box encoding, variances in the config). Anchor order:
level, row, column, size, aspect ratio; the Rust side (camera/src/vision/detector/anchors.rs)
rebuilds them from the same config, which is copied next to the model.

Usage (see README.md):
    python training/train.py --data DIR [--data DIR ...] --out assets/models
    python training/train.py --stream SEED:FRAMES [--stream ...] --out DIR  (lagoon.DetectorDataset)
"""

import argparse
import json
import math
import random
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F
from PIL import Image
from torchvision.ops import box_iou, nms

HERE = Path(__file__).resolve().parent


# --------------------------------------------------------------------------- model
def divisible(v, d=8):
    return max(d, int(v + d / 2) // d * d)


class ConvBN(nn.Sequential):
    def __init__(self, cin, cout, k=3, s=1, groups=1, act=True):
        layers = [nn.Conv2d(cin, cout, k, s, k // 2, groups=groups, bias=False), nn.BatchNorm2d(cout)]
        if act:
            layers.append(nn.ReLU6(inplace=True))
        super().__init__(*layers)


class InvertedResidual(nn.Module):
    def __init__(self, cin, cout, stride, expand):
        super().__init__()
        hidden = cin * expand
        layers = [] if expand == 1 else [ConvBN(cin, hidden, 1)]
        layers += [ConvBN(hidden, hidden, 3, stride, groups=hidden), ConvBN(hidden, cout, 1, act=False)]
        self.block = nn.Sequential(*layers)
        self.residual = stride == 1 and cin == cout

    def forward(self, x):
        y = self.block(x)
        return x + y if self.residual else y


class MobileNetV2Features(nn.Module):
    """MobileNetV2 trunk; returns the stride-8, -16 and -32 feature maps."""

    SETTINGS = [(1, 16, 1, 1), (6, 24, 2, 2), (6, 32, 3, 2), (6, 64, 4, 2), (6, 96, 3, 1), (6, 160, 3, 2), (6, 320, 1, 1)]
    TAPS = (2, 4, 6)  # after these stages: stride 8, 16, 32

    def __init__(self, width):
        super().__init__()
        cin = divisible(32 * width)
        self.stem = ConvBN(3, cin, 3, 2)
        self.stages = nn.ModuleList()
        self.channels = []
        for i, (t, c, n, s) in enumerate(self.SETTINGS):
            cout = divisible(c * width)
            blocks = [InvertedResidual(cin if j == 0 else cout, cout, s if j == 0 else 1, t) for j in range(n)]
            self.stages.append(nn.Sequential(*blocks))
            cin = cout
            if i in self.TAPS:
                self.channels.append(cout)

    def forward(self, x):
        x = self.stem(x)
        out = []
        for i, stage in enumerate(self.stages):
            x = stage(x)
            if i in self.TAPS:
                out.append(x)
        return out


class SSDLite(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        self.backbone = MobileNetV2Features(cfg["width_mult"])
        a = len(cfg["levels"][0]["sizes"]) * len(cfg["aspect_ratios"])
        self.anchors_per_cell = a
        hc = cfg["head_channels"]
        self.necks = nn.ModuleList(ConvBN(c, hc, 1) for c in self.backbone.channels)
        self.heads = nn.ModuleList(
            nn.Sequential(ConvBN(hc, hc, 3, groups=hc), nn.Conv2d(hc, a * 5, 1)) for _ in self.backbone.channels
        )
        prior = 0.01
        for h in self.heads:
            nn.init.zeros_(h[1].bias)
            with torch.no_grad():
                h[1].bias.view(a, 5)[:, 0] = -math.log((1 - prior) / prior)

    def forward(self, x):
        logits, deltas = [], []
        for f, neck, head in zip(self.backbone(x), self.necks, self.heads):
            y = head(neck(f))  # [B, A*5, H, W]
            b, _, h, w = y.shape
            y = y.view(b, self.anchors_per_cell, 5, h, w).permute(0, 3, 4, 1, 2).reshape(b, -1, 5)
            logits.append(y[..., 0])
            deltas.append(y[..., 1:])
        return torch.cat(logits, 1), torch.cat(deltas, 1)


class Exported(nn.Module):
    def __init__(self, model):
        super().__init__()
        self.model = model

    def forward(self, image):
        logits, deltas = self.model(image)
        return torch.sigmoid(logits), deltas


def anchors(cfg, s):
    """[A, 4] anchors (cx, cy, w, h) for an s x s input, in input pixels; order level, row,
    column, size, ratio."""
    out = []
    for level in cfg["levels"]:
        stride = level["stride"]
        n = math.ceil(s / stride)
        for row in range(n):
            for col in range(n):
                cx, cy = (col + 0.5) * stride, (row + 0.5) * stride
                for size in level["sizes"]:
                    for ar in cfg["aspect_ratios"]:
                        out.append([cx, cy, size * math.sqrt(ar), size / math.sqrt(ar)])
    return torch.tensor(out, dtype=torch.float32)


def prior_keep(boxes, sensor, cfg):
    """Mask of `boxes` ([N, 4], input px) that the cap-width prior admits: no wider (raw y
    extent) than `max_width_ratio` caps at their row on flat water. The same test as
    `camera/src/vision/size_prior.rs` (`CapSizePrior::kinect`, whose constants the config's
    `size_prior` block copies; a Rust test keeps them equal)."""
    p = cfg["size_prior"]
    fx, fy = p["focal_px"][sensor]
    k = cfg["roi_raw"][2] / cfg["input_size"]
    u = (boxes[:, 0] + boxes[:, 2]) / 2 * k + cfg["roi_raw"][0]
    below = torch.atan((p["principal_u_px"] - u) / fx)
    depression = p["pitch_down_rad"] + below
    depth = p["camera_height_m"] / torch.sin(depression).clamp(min=1e-6) * torch.cos(below)
    width = (boxes[:, 3] - boxes[:, 1]) * k
    return (depression > 0) & (width <= p["max_width_ratio"] * fy * p["cap_diameter_m"] / depth)


def to_corners(b):
    return torch.cat([b[:, :2] - b[:, 2:] / 2, b[:, :2] + b[:, 2:] / 2], 1)


def encode(gt, anc, var):
    wh = (gt[:, 2:] - gt[:, :2]).clamp(min=1e-3)
    c = (gt[:, :2] + gt[:, 2:]) / 2
    return torch.cat([(c - anc[:, :2]) / anc[:, 2:] / var[0], torch.log(wh / anc[:, 2:]) / var[1]], 1)


def decode(d, anc, var):
    c = anc[:, :2] + d[:, :2] * var[0] * anc[:, 2:]
    wh = anc[:, 2:] * torch.exp((d[:, 2:] * var[1]).clamp(max=6))
    return torch.cat([c - wh / 2, c + wh / 2], 1)


# --------------------------------------------------------------------------- data
def load_record(rec_path, root, roi, min_box):
    """One frame of a `lagoon dataset` directory, cropped to the region of interest (the only
    part the detector ever sees): (image HxWx3 uint8, sensor, split, boxes, ignore, caps), boxes
    in region pixels. A cap that counts is visible, >= 30 % unoccluded and >= `min_box` px on
    its shorter side; other caps are ignored, among them caps in frame whose every pixel is
    hidden (by water or the hull) over their projected box: a cap just under the surface still
    shows through the water, and is no negative."""
    rec = json.loads(rec_path.read_text())
    return frame_of(rec, np.asarray(Image.open(root / rec["image"])), roi, min_box)


def frame_of(rec, img, roi, min_box):
    """`load_record` of a frame's record and image (raw frame, H x W x 3 or H x W uint8), from
    a file or streamed by `lagoon.DetectorDataset`."""
    x0, y0, w, h = roi
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, 2)
    img = np.array(img[y0:y0 + h, x0:x0 + w, :3], copy=True)
    shift = np.array([x0, y0, x0, y0], np.float32)
    boxes, ignore, caps = [], [], []
    for cap in rec["labels"]["caps"]:
        b = cap["bbox_px"]
        if b is None:
            if cap["unoccluded_pixels"] > 0:
                ignore.append(cap["projected_bbox_px"])
            continue
        small = min(b[2] - b[0], b[3] - b[1]) < min_box
        if cap["visible"] and cap["visible_fraction"] >= 0.3 and not small:
            boxes.append(b)
        else:
            ignore.append(b)
        caps.append(dict(cap, bbox_px=(np.array(b, np.float32) - shift).tolist()))
    as_boxes = lambda v: np.array(v, np.float32).reshape(-1, 4) - shift
    return dict(image=img, sensor=rec["sensor"], split=rec["split"], boxes=as_boxes(boxes),
                ignore=as_boxes(ignore), caps=caps)


def load_dataset(root, roi, min_box, workers=2):
    """All frames of a `lagoon dataset` directory (see `load_record`), decoded in parallel."""
    root = Path(root)
    paths = sorted((root / "records").glob("*.json"))
    with ThreadPoolExecutor(workers) as pool:
        return list(pool.map(lambda p: load_record(p, root, roi, min_box), paths))


def stream_dataset(seed, frames, roi, min_box):
    """The frames `lagoon dataset --seed SEED --frames FRAMES` would write (see `load_record`),
    rendered on the fly by the `lagoon` Python package instead of read from a directory."""
    import lagoon

    return [frame_of(rec, img, roi, min_box) for img, _, rec in lagoon.DetectorDataset(seed, frames)]


def cap_bank(frames):
    """Elliptical cap cut-outs (patch, alpha, sensor) from well-visible, untruncated caps."""
    bank = []
    for f in frames:
        for cap in f["caps"]:
            b = cap["bbox_px"]
            if b is None or not cap["visible"] or cap["truncated"] or cap["visible_fraction"] < 0.9:
                continue
            x0, y0, x1, y1 = (int(v) for v in b)
            h, w = f["image"].shape[:2]
            if x1 - x0 < 8 or y1 - y0 < 8 or x0 < 0 or y0 < 0 or x1 > w or y1 > h:
                continue
            patch = f["image"][y0:y1, x0:x1].astype(np.float32)
            h, w = patch.shape[:2]
            yy, xx = np.mgrid[0:h, 0:w]
            r = ((xx + 0.5 - w / 2) / (w / 2)) ** 2 + ((yy + 0.5 - h / 2) / (h / 2)) ** 2
            alpha = np.clip((1.08 - r) / 0.16, 0, 1)[..., None].astype(np.float32)
            bank.append((patch, alpha, f["sensor"]))
    return bank


def crop_resize(img, u0, v0, side, size):
    t = torch.from_numpy(img[v0:v0 + side, u0:u0 + side]).permute(2, 0, 1).float()[None]
    return F.interpolate(t, size=(size, size), mode="bilinear", align_corners=False)[0]


def window_boxes(boxes, u0, v0, side, size):
    """Boxes moved into a window and scaled; those with < 60 % inside are returned as ignore."""
    if len(boxes) == 0:
        return np.zeros((0, 4), np.float32), np.zeros((0, 4), np.float32)
    b = boxes - np.array([u0, v0, u0, v0], np.float32)
    c = np.clip(b, 0, side)
    area = lambda x: np.clip(x[:, 2] - x[:, 0], 0, None) * np.clip(x[:, 3] - x[:, 1], 0, None)
    frac = area(c) / np.maximum(area(b), 1e-6)
    k = size / side
    keep, part = c[frac >= 0.6] * k, c[(frac > 0) & (frac < 0.6)] * k
    return keep, part


def sample(frame, bank, cfg, rng, train):
    """One input: at evaluation the region of interest resized to `input_size`; in training a
    `crop_size` window at the inference scale (times a random zoom), centred near a cap that
    counts with `cap_crop_probability`, anywhere in the frame otherwise. The detector is fully
    convolutional, so small crops at the inference scale train it at a fraction of the cost."""
    h, w = frame["image"].shape[:2]  # the region of interest
    roi = cfg["roi_raw"]
    if not train:
        size = cfg["input_size"]
        u0, v0, side = 0, 0, w
    else:
        t = cfg["train"]
        size = t["crop_size"]
        scale = cfg["input_size"] / roi[2] * rng.uniform(*t["zoom"])  # input px per raw px
        side = min(h, int(round(size / scale)))
        boxes = frame["boxes"]
        negatives = frame.get("negatives", ())
        if len(negatives) and rng.random() < t["negative_crop_probability"]:
            b = negatives[rng.randrange(len(negatives))]
            cx, cy = (b[0] + b[2]) / 2, (b[1] + b[3]) / 2
            u0 = int(np.clip(cx - rng.uniform(0.15, 0.85) * side, 0, w - side))
            v0 = int(np.clip(cy - rng.uniform(0.15, 0.85) * side, 0, h - side))
        elif len(boxes) and rng.random() < t["cap_crop_probability"]:
            b = boxes[rng.randrange(len(boxes))]
            cx, cy = (b[0] + b[2]) / 2, (b[1] + b[3]) / 2
            u0 = int(np.clip(cx - rng.uniform(0.15, 0.85) * side, 0, w - side))
            v0 = int(np.clip(cy - rng.uniform(0.15, 0.85) * side, 0, h - side))
        else:
            u0, v0 = rng.randint(0, w - side), rng.randint(0, h - side)
    x = crop_resize(frame["image"], u0, v0, side, size)
    boxes, part = window_boxes(frame["boxes"], u0, v0, side, size)
    ign_a, ign_b = window_boxes(frame["ignore"], u0, v0, side, size)
    ignore = np.concatenate([part, ign_a, ign_b])
    if train:
        same = [b for b in bank if b[2] == frame["sensor"]]
        if same and rng.random() < cfg["train"]["paste_probability"]:
            extra = []
            for _ in range(rng.randint(1, 2)):
                patch, alpha, _ = same[rng.randrange(len(same))]
                s = rng.uniform(0.6, 1.6) * size / side
                ph, pw = max(6, int(patch.shape[0] * s)), max(6, int(patch.shape[1] * s))
                if ph >= size or pw >= size:
                    continue
                px, py = rng.randint(0, size - pw), rng.randint(0, size - ph)
                new = np.array([px, py, px + pw, py + ph], np.float32)
                if len(boxes) and box_iou(torch.tensor(new[None]), torch.tensor(boxes)).max() > 0:
                    continue
                p = F.interpolate(torch.from_numpy(patch).permute(2, 0, 1)[None], size=(ph, pw), mode="bilinear", align_corners=False)[0]
                a = F.interpolate(torch.from_numpy(alpha).permute(2, 0, 1)[None], size=(ph, pw), mode="bilinear", align_corners=False)[0]
                region = x[:, py:py + ph, px:px + pw]
                x[:, py:py + ph, px:px + pw] = a * p + (1 - a) * region
                extra.append(new)
            if extra:
                boxes = np.concatenate([boxes, np.array(extra, np.float32)])
        if rng.random() < 0.5:  # raw rows mirrored: the upright view mirrored left-right
            x = x.flip(1)
            flip = lambda b: np.stack([b[:, 0], size - b[:, 3], b[:, 2], size - b[:, 1]], 1) if len(b) else b
            boxes, ignore = flip(boxes), flip(ignore)
        gain = rng.uniform(0.6, 1.4)
        bias = rng.uniform(-25, 25)
        x = x * gain + bias
        if frame["sensor"] == "Rgb":
            grey = x.mean(0, keepdim=True)
            x = grey + (x - grey) * rng.uniform(0.6, 1.3)
        x = x + torch.randn_like(x) * rng.uniform(0, 6)
        x = x.clamp(0, 255)
    x = (x / 255.0 - cfg["mean"]) / cfg["std"]
    return x, torch.from_numpy(boxes.reshape(-1, 4)), torch.from_numpy(ignore.reshape(-1, 4))


# --------------------------------------------------------------------------- training
def targets(boxes, ignore, anc_xyxy, anc, cfg):
    t = cfg["train"]
    a = anc.shape[0]
    label = torch.zeros(a)
    reg = torch.zeros(a, 4)
    if len(boxes):
        iou = box_iou(anc_xyxy, boxes)  # [A, G]
        best, idx = iou.max(1)
        label[(best >= t["negative_iou"]) & (best < t["positive_iou"])] = -1
        pos = best >= t["positive_iou"]
        forced = iou.argmax(0)
        pos[forced] = True
        idx[forced] = torch.arange(len(boxes))
        label[pos] = 1
        reg = encode(boxes[idx], anc, cfg["box_variance"])
    if len(ignore):
        ign = box_iou(anc_xyxy, ignore).max(1).values >= 0.3
        label[ign & (label == 0)] = -1
    return label, reg


def focal_loss(logits, label):
    valid = label >= 0
    p = torch.sigmoid(logits[valid])
    y = label[valid]
    ce = F.binary_cross_entropy_with_logits(logits[valid], y, reduction="none")
    pt = p * y + (1 - p) * (1 - y)
    w = (0.25 * y + 0.75 * (1 - y)) * (1 - pt) ** 2
    return (w * ce).sum()


def average_precision(dets, gts):
    """VOC-style AP at IoU 0.5 (all-point interpolation). dets: [(frame, score, box)], gts: {frame: (boxes, ignore)}."""
    npos = sum(len(g[0]) for g in gts.values())
    if npos == 0:
        return float("nan")
    dets = sorted(dets, key=lambda d: -d[1])
    used = {k: np.zeros(len(g[0]), bool) for k, g in gts.items()}
    tp, fp = [], []
    for k, _, b in dets:
        g, ign = gts[k]
        bt = torch.tensor([b])
        if len(g):
            iou = box_iou(bt, torch.tensor(g))[0].numpy()
            j = int(iou.argmax())
            if iou[j] >= 0.5:
                if not used[k][j]:
                    used[k][j] = True
                    tp.append(1), fp.append(0)
                continue
        if len(ign) and box_iou(bt, torch.tensor(ign))[0].max() >= 0.3:
            continue
        tp.append(0), fp.append(1)
    tp, fp = np.cumsum(tp), np.cumsum(fp)
    rec = tp / npos
    prec = tp / np.maximum(tp + fp, 1e-9)
    mrec = np.concatenate([[0], rec, [1]])
    mpre = np.concatenate([[0], prec, [0]])
    for i in range(len(mpre) - 2, -1, -1):
        mpre[i] = max(mpre[i], mpre[i + 1])
    i = np.where(mrec[1:] != mrec[:-1])[0]
    return float(((mrec[i + 1] - mrec[i]) * mpre[i + 1]).sum())


@torch.no_grad()
def evaluate(model, frames, cfg, anc):
    """Held-out AP50 of the network alone and with the cap-width prior (as deployed)."""
    model.eval()
    dets, prior_dets, gts = [], [], {}
    for k, f in enumerate(frames):
        x, boxes, ignore = sample(f, [], cfg, None, False)
        logits, deltas = model(x[None])
        scores = torch.sigmoid(logits[0])
        keep = scores >= 0.05
        b = decode(deltas[0][keep], anc[keep], cfg["box_variance"])
        s = scores[keep]
        admitted = prior_keep(b, f["sensor"], cfg)
        for out, bb, ss in ((dets, b, s), (prior_dets, b[admitted], s[admitted])):
            order = nms(bb, ss, cfg["nms_iou"])[: cfg["max_detections"]]
            out += [(k, float(ss[i]), bb[i].tolist()) for i in order]
        gts[k] = (boxes.numpy(), ignore.numpy())
    model.train()
    return average_precision(dets, gts), average_precision(prior_dets, gts)


@torch.no_grad()
def mine_negatives(model, frames, cfg, anc, rng):
    """Hard negatives: boxes (region px) where `model` scores >= `train.mine_score` on up to
    `train.mine_frames` training frames away from every cap (IoU < 0.1 with caps that count
    or are ignored) and that the cap-width prior admits (it drops the rest at inference):
    lily pads, distant buoys, lens droplets, glints. Training crops are then centred on them
    with `train.negative_crop_probability`."""
    t = cfg["train"]
    model.eval()
    picked = rng.sample(range(len(frames)), min(t["mine_frames"], len(frames)))
    k = cfg["roi_raw"][2] / cfg["input_size"]  # region px per input px
    found = 0
    for i in picked:
        f = frames[i]
        x, boxes, ignore = sample(f, [], cfg, None, False)
        logits, deltas = model(x[None])
        scores = torch.sigmoid(logits[0])
        keep = scores >= t["mine_score"]
        if not keep.any():
            continue
        b = decode(deltas[0][keep], anc[keep], cfg["box_variance"])
        s = scores[keep]
        admitted = prior_keep(b, f["sensor"], cfg)
        b, s = b[admitted], s[admitted]
        b = b[nms(b, s, cfg["nms_iou"])]
        known = torch.cat([boxes, ignore])
        if len(known):
            b = b[box_iou(b, known).max(1).values < 0.1]
        if len(b):
            f["negatives"] = (b * k).numpy()
            found += len(b)
    model.train()
    return found


def dataset_info(root):
    """Seed and frame count of a `lagoon dataset` directory (its dataset.json)."""
    meta = json.loads((Path(root) / "dataset.json").read_text())
    return dict(path=str(root), seed=meta["seed"], frames=meta["frames"])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", action="append", default=[], help="dataset directory written by `lagoon dataset`")
    ap.add_argument("--stream", action="append", default=[], metavar="SEED:FRAMES",
                    help="a dataset rendered on the fly by the lagoon package (lagoon.DetectorDataset) instead of read")
    ap.add_argument("--config", default=str(HERE / "config.json"))
    ap.add_argument("--out", default=str(HERE.parent / "assets" / "models"))
    ap.add_argument("--name", default="amussel_ssdlite")
    ap.add_argument("--epochs", type=int, help="override the config's epoch count")
    ap.add_argument("--init", help="start from the weights of an earlier run (its <name>.pt)")
    ap.add_argument("--train-overrides", help="JSON file of `train` settings that replace the config's")
    ap.add_argument("--mine", action="store_true",
                    help="with --init: first mine hard negatives with those weights (see mine_negatives)")
    args = ap.parse_args()

    cfg = json.loads(Path(args.config).read_text())
    if args.train_overrides:
        cfg["train"].update(json.loads(Path(args.train_overrides).read_text()))
    t = cfg["train"]
    random.seed(t["seed"])
    np.random.seed(t["seed"])
    torch.manual_seed(t["seed"])
    torch.set_num_threads(t["threads"])
    epochs = args.epochs or t["epochs"]

    start = time.time()
    if not args.data and not args.stream:
        ap.error("give --data or --stream")
    frames = [f for d in args.data for f in load_dataset(d, cfg["roi_raw"], cfg["min_box_px"])]
    for spec in args.stream:
        seed, count = (int(v) for v in spec.split(":"))
        frames += stream_dataset(seed, count, cfg["roi_raw"], cfg["min_box_px"])
    train = [f for f in frames if f["split"] != "test"]
    val = [f for f in frames if f["split"] == "test"]
    bank = cap_bank(train)
    print(f"{len(train)} training frames ({sum(len(f['boxes']) for f in train)} caps), {len(val)} held-out frames, "
          f"{len(bank)} cut-outs; loaded in {(time.time() - start) / 60:.1f} min", flush=True)

    model = SSDLite(cfg)
    if args.init:
        model.load_state_dict(torch.load(args.init))
    anc = anchors(cfg, cfg["input_size"])  # evaluation and export: the whole region of interest
    crop_anc = anchors(cfg, t["crop_size"])  # training crops
    crop_anc_xyxy = to_corners(crop_anc)
    opt = torch.optim.AdamW(model.parameters(), lr=t["lr"], weight_decay=t["weight_decay"])
    steps_per_epoch = math.ceil(len(train) / t["batch_size"])
    budget_s = 60 * t["time_budget_min"]

    def learning_rate(step, elapsed_s):
        # Warm-up over the first 50 steps, then cosine decay over whichever of the epoch count
        # or the time budget runs out first.
        progress = max(step / (epochs * steps_per_epoch), elapsed_s / budget_s)
        warm = min(1.0, (step + 1) / 50)
        return t["lr"] * warm * 0.5 * (1 + math.cos(math.pi * min(progress, 1.0)))

    rng = random.Random(t["seed"])
    mined = 0
    if args.mine:
        if not args.init:
            ap.error("--mine needs --init")
        mine_start = time.time()
        mined = mine_negatives(model, train, cfg, anc, rng)
        print(f"{mined} hard negatives mined in {(time.time() - mine_start) / 60:.1f} min", flush=True)
    start = time.time()
    history = []
    done_epochs = 0
    step = 0
    best = (-1.0, 0, None)  # held-out AP50, epoch, weights
    for epoch in range(epochs):
        order = list(range(len(train)))
        rng.shuffle(order)
        total = 0.0
        for s in range(steps_per_epoch):
            batch = [sample(train[i], bank, cfg, rng, True) for i in order[s * t["batch_size"]:(s + 1) * t["batch_size"]]]
            x = torch.stack([b[0] for b in batch])
            tg = [targets(b[1], b[2], crop_anc_xyxy, crop_anc, cfg) for b in batch]
            label = torch.stack([g[0] for g in tg])
            reg = torch.stack([g[1] for g in tg])
            logits, deltas = model(x)
            pos = label == 1
            npos = max(1.0, float(pos.sum()))
            loss = (focal_loss(logits, label) + F.smooth_l1_loss(deltas[pos], reg[pos], reduction="sum", beta=0.11)) / npos
            for group in opt.param_groups:
                group["lr"] = learning_rate(step, time.time() - start)
            opt.zero_grad()
            loss.backward()
            opt.step()
            step += 1
            total += loss.item()
        done_epochs = epoch + 1
        network_ap50, ap50 = evaluate(model, val, cfg, anc) if val else (float("nan"), float("nan"))
        if not ap50 <= best[0]:  # keeps the first epoch when there is no held-out split (NaN)
            best = (ap50, done_epochs, {k: v.clone() for k, v in model.state_dict().items()})
        elapsed = (time.time() - start) / 60
        history.append(dict(epoch=done_epochs, loss=total / steps_per_epoch, heldout_ap50=ap50,
                            heldout_network_ap50=network_ap50, minutes=round(elapsed, 2)))
        print(f"epoch {done_epochs}/{epochs} loss {total / steps_per_epoch:.4f} held-out AP50 {ap50:.4f} "
              f"(network alone {network_ap50:.4f}) {elapsed:.1f} min", flush=True)
        if elapsed * 60 * (1 + 1 / done_epochs) > budget_s:  # the next epoch would overrun
            print("time budget reached", flush=True)
            break
    ap50, best_epoch, weights = best
    model.load_state_dict(weights)
    print(f"exporting epoch {best_epoch}: held-out AP50 {ap50:.4f}")

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model.eval()
    onnx_path = out / f"{args.name}.onnx"
    dummy = torch.zeros(1, 3, cfg["input_size"], cfg["input_size"])
    torch.onnx.export(Exported(model), dummy, str(onnx_path), input_names=["image"], output_names=["scores", "deltas"],
                      opset_version=17, dynamo=False)
    (out / f"{args.name}.json").write_text(json.dumps(cfg, indent=2) + "\n")
    torch.save(model.state_dict(), out / f"{args.name}.pt")
    streamed = [dict(stream="lagoon.DetectorDataset", seed=int(v.split(":")[0]), frames=int(v.split(":")[1]))
                for v in args.stream]
    summary = dict(data=[dataset_info(d) for d in args.data] + streamed, frames_train=len(train),
                   caps_train=int(sum(len(f["boxes"]) for f in train)), frames_heldout=len(val),
                   caps_heldout=int(sum(len(f["boxes"]) for f in val)), cutouts=len(bank), seed=t["seed"],
                   epochs_run=done_epochs, exported_epoch=best_epoch, samples_seen=step * t["batch_size"],
                   minutes=round((time.time() - start) / 60, 1), heldout_ap50=ap50, history=history,
                   anchors=int(anc.shape[0]), torch=torch.__version__, init=args.init,
                   hard_negatives=mined)
    (out / f"{args.name}.train.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps({k: v for k, v in summary.items() if k != "history"}))


if __name__ == "__main__":
    main()
