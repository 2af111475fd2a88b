#!/usr/bin/env python3
"""Trains the detector's second stage: a small CNN that rescores the SSDLite's candidates
from a crop of the frame around each box, and exports it to ONNX.

The SSDLite sees the region of interest at 0.8x and scores its anchors from features shared
by the whole frame; its scores for caps and for cap-like things (lens droplets lit by a low
sun, lily pads, debris, glints) overlap between 0.2 and 0.6. The verifier looks again at each
of the few boxes left after the cap-width prior and NMS, at full resolution and with
`context` box sizes of surroundings, and its probability is fused with the SSDLite's score:
`score = ssd^(1 - weight) * verifier^weight`.

    python training/verifier.py mine  --detector assets/models/amussel_ssdlite --data DIR ... --out CROPS.npz
    python training/verifier.py train --crops CROPS.npz [--crops ...] --out assets/models
    python training/verifier.py eval  --detector assets/models/amussel_ssdlite --verifier assets/models/amussel_ssdlite.verifier --data DIR

`mine` runs the detector over the train and val frames of each dataset (the test split stays
held out) and keeps every candidate that survives as at inference (score >= 0.05, the prior,
NMS, the first `max_detections`): a positive at IoU >= 0.5 with a cap that counts, a negative
below 0.3 with every cap (ignored ones too), dropped in between; each cap that counts also
gives `jitter_copies` crops around its box, moved and scaled as the detector's boxes are.
The crop is the same as the Rust side's (`camera/src/vision/detector/verifier.rs`): a square
of side max(context * longer box side, min_side_px) centred on the box, sampled bilinearly at
`size` x `size` pixel centres, clamped to the region of interest.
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
from torchvision.ops import box_iou, nms

import train as T

HERE = Path(__file__).resolve().parent


def crop(img, box, v):
    """The verifier's input for `box` (region px, x0 y0 x1 y1) of `img` (H x W x 3 uint8):
    float32 [size, size, 3], 0-255."""
    h, w = img.shape[:2]
    cx, cy = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
    side = max(v["context"] * max(box[2] - box[0], box[3] - box[1]), v["min_side_px"])
    t = (np.arange(v["size"], dtype=np.float32) + 0.5) * (side / v["size"]) - side / 2 - 0.5
    xs, ys = np.clip(cx + t, 0, w - 1), np.clip(cy + t, 0, h - 1)
    x0, y0 = np.floor(xs).astype(int), np.floor(ys).astype(int)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx, fy = (xs - x0)[None, :, None], (ys - y0)[:, None, None]
    im = img.astype(np.float32)
    top = im[y0][:, x0] * (1 - fx) + im[y0][:, x1] * fx
    bottom = im[y1][:, x0] * (1 - fx) + im[y1][:, x1] * fx
    return top * (1 - fy) + bottom * fy


class Verifier(nn.Module):
    """Six 3x3 convolutions with batch norm and ReLU (three of stride 2), global average pool,
    one logit."""

    def __init__(self, v):
        super().__init__()
        c = v["channels"]
        self.features = nn.Sequential(
            T.ConvBN(3, c[0]), T.ConvBN(c[0], c[1], s=2), T.ConvBN(c[1], c[1]),
            T.ConvBN(c[1], c[2], s=2), T.ConvBN(c[2], c[2]), T.ConvBN(c[2], c[3], s=2))
        self.head = nn.Linear(c[3], 1)

    def forward(self, x):
        return self.head(self.features(x).mean((2, 3)))[:, 0]


class Exported(nn.Module):
    """`crops` [N, 3, S, S] normalised -> `probability` [N]."""

    def __init__(self, model):
        super().__init__()
        self.model = model

    def forward(self, crops):
        return torch.sigmoid(self.model(crops))


def normalise(crops, cfg):
    """[N, S, S, 3] 0-255 -> [N, 3, S, S] as the detector's input."""
    x = torch.from_numpy(np.ascontiguousarray(crops, dtype=np.float32)).permute(0, 3, 1, 2)
    return (x / 255 - cfg["mean"]) / cfg["std"]


def load_detector(prefix):
    cfg = json.loads(Path(prefix + ".json").read_text())
    # The prior's constants (kept equal to the Rust side's by a test); older model configs lack them.
    cfg["size_prior"] = json.loads((HERE / "config.json").read_text())["size_prior"]
    model = T.SSDLite(cfg)
    model.load_state_dict(torch.load(prefix + ".pt"))
    model.eval()
    return model, cfg, T.anchors(cfg, cfg["input_size"])


@torch.no_grad()
def candidates(model, cfg, anc, f):
    """The detector's boxes (region px) and scores for frame `f`, as at inference before the
    verifier: score >= 0.05, the cap-width prior, NMS, the first `max_detections`."""
    x, _, _ = T.sample(f, [], cfg, None, False)
    logits, deltas = model(x[None])
    scores = torch.sigmoid(logits[0])
    keep = scores >= 0.05
    b = T.decode(deltas[0][keep], anc[keep], cfg["box_variance"])
    s = scores[keep]
    admitted = T.prior_keep(b, f["sensor"], cfg)
    b, s = b[admitted], s[admitted]
    order = nms(b, s, cfg["nms_iou"])[: cfg["max_detections"]]
    k = cfg["roi_raw"][2] / cfg["input_size"]
    return b[order] * k, s[order]


def frames_of(root, cfg, keep_split, chunk=64):
    """The frames of a dataset whose split `keep_split` accepts, decoded `chunk` at a time (a
    whole dataset would not fit in memory)."""
    root = Path(root)
    paths = sorted((root / "records").glob("*.json"))
    with ThreadPoolExecutor(2) as pool:
        for i in range(0, len(paths), chunk):
            load = lambda p: T.load_record(p, root, cfg["roi_raw"], cfg["min_box_px"])
            yield from (f for f in pool.map(load, paths[i:i + chunk]) if keep_split(f["split"]))


def jittered(box, rng):
    """`box` moved by up to 15 % of its size and scaled by 0.8-1.25, as the detector's boxes
    scatter around a cap."""
    w, h = box[2] - box[0], box[3] - box[1]
    cx = (box[0] + box[2]) / 2 + rng.uniform(-0.15, 0.15) * w
    cy = (box[1] + box[3]) / 2 + rng.uniform(-0.15, 0.15) * h
    z = math.exp(rng.uniform(math.log(0.8), math.log(1.25)))
    return [cx - w * z / 2, cy - h * z / 2, cx + w * z / 2, cy + h * z / 2]


def mine(args, v):
    model, cfg, anc = load_detector(args.detector)
    rng = random.Random(v["train"]["seed"])
    crops, labels = [], []
    for d in args.data:
        start = time.time()
        count = 0
        for f in frames_of(d, cfg, lambda split: split != "test"):
            count += 1
            boxes, _ = candidates(model, cfg, anc, f)
            gt = torch.from_numpy(f["boxes"])
            known = torch.cat([gt, torch.from_numpy(f["ignore"])])
            hit = box_iou(boxes, gt).max(1).values if len(gt) else torch.zeros(len(boxes))
            near = box_iou(boxes, known).max(1).values if len(known) else torch.zeros(len(boxes))
            for b, iou, n in zip(boxes.tolist(), hit.tolist(), near.tolist()):
                if iou >= 0.5 or n < 0.3:
                    crops.append(crop(f["image"], b, v).round().astype(np.uint8))
                    labels.append(int(iou >= 0.5))
            for b in f["boxes"].tolist():
                for _ in range(v["train"]["jitter_copies"]):
                    crops.append(crop(f["image"], jittered(b, rng), v).round().astype(np.uint8))
                    labels.append(1)
        print(f"{d}: {count} frames, {len(labels)} crops so far ({sum(labels)} positive), "
              f"{(time.time() - start) / 60:.1f} min", flush=True)
    if not crops:
        raise SystemExit(f"no boxes or caps in the train/val frames of {args.data}: nothing to train on")
    np.savez(args.out, crops=np.stack(crops), labels=np.array(labels, np.uint8))


def augment(x, rng):
    """Row mirroring (the upright view left-right), gain and offset jitter, on normalised crops."""
    flip = torch.rand(len(x), generator=rng) < 0.5
    x = torch.where(flip[:, None, None, None], x.flip(2), x)
    gain = 1 + 0.25 * (torch.rand(len(x), 1, 1, 1, generator=rng) - 0.5)
    offset = 0.3 * (torch.rand(len(x), 1, 1, 1, generator=rng) - 0.5)
    return x * gain + offset


def train(args, v, cfg):
    t = v["train"]
    torch.manual_seed(t["seed"])
    torch.set_num_threads(t["threads"])
    rng = torch.Generator().manual_seed(t["seed"])
    parts = [np.load(p) for p in args.crops]
    crops = np.concatenate([p["crops"] for p in parts])
    labels = torch.from_numpy(np.concatenate([p["labels"] for p in parts])).float()
    x_all = normalise(crops, cfg)
    model = Verifier(v)
    opt = torch.optim.AdamW(model.parameters(), lr=t["lr"], weight_decay=t["weight_decay"])
    n, bs = len(labels), t["batch_size"]
    steps = t["epochs"] * math.ceil(n / bs)
    start, step = time.time(), 0
    print(f"{n} crops, {int(labels.sum())} positive", flush=True)
    for epoch in range(t["epochs"]):
        order = torch.randperm(n, generator=rng)
        total = 0.0
        for s in range(0, n, bs):
            idx = order[s:s + bs]
            logits = model(augment(x_all[idx], rng))
            loss = F.binary_cross_entropy_with_logits(logits, labels[idx])
            for g in opt.param_groups:
                g["lr"] = t["lr"] * min(1.0, (step + 1) / 100) * 0.5 * (1 + math.cos(math.pi * step / steps))
            opt.zero_grad()
            loss.backward()
            opt.step()
            step += 1
            total += loss.item() * len(idx)
        print(f"epoch {epoch + 1}/{t['epochs']} loss {total / n:.4f} {(time.time() - start) / 60:.1f} min", flush=True)
    model.eval()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    dummy = torch.zeros(1, 3, v["size"], v["size"])
    torch.onnx.export(Exported(model), dummy, str(out / f"{args.name}.onnx"), input_names=["crops"],
                      output_names=["probability"], dynamic_axes={"crops": {0: "n"}, "probability": {0: "n"}},
                      opset_version=17, dynamo=False)
    torch.save(model.state_dict(), out / f"{args.name}.pt")
    (out / f"{args.name}.json").write_text(json.dumps(v, indent=2) + "\n")
    summary = dict(crops=[str(p) for p in args.crops], samples=n, positives=int(labels.sum()),
                   epochs=t["epochs"], minutes=round((time.time() - start) / 60, 1), final_loss=total / n,
                   torch=torch.__version__)
    (out / f"{args.name}.train.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps(summary))


@torch.no_grad()
def evaluate(args, v):
    """Held-out AP50 (test splits) of the detector alone and rescored, for each weight."""
    model, cfg, anc = load_detector(args.detector)
    ver = Verifier(v)
    ver.load_state_dict(torch.load(args.verifier + ".pt"))
    ver.eval()
    weights = [0.0, 0.25, 0.5, 0.75, 1.0]
    dets = {w: [] for w in weights}
    gts = {}
    for d in args.data:
        for f in frames_of(d, cfg, lambda split: split == "test" or args.all_splits):
            k = len(gts)
            boxes, s = candidates(model, cfg, anc, f)
            p = torch.sigmoid(ver(normalise(np.stack([crop(f["image"], b, v) for b in boxes.tolist()]), cfg))) \
                if len(boxes) else torch.zeros(0)
            kr = cfg["input_size"] / cfg["roi_raw"][2]
            for w in weights:
                fused = s ** (1 - w) * p ** w
                dets[w] += [(k, float(fused[i]), (boxes[i] * kr).tolist()) for i in range(len(boxes))]
            gts[k] = (f["boxes"] * kr, f["ignore"] * kr)
    print(json.dumps({str(w): round(T.average_precision(dets[w], gts), 4) for w in weights}), flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=["mine", "train", "eval"])
    ap.add_argument("--config", default=str(HERE / "verifier.json"))
    ap.add_argument("--detector", default=str(HERE.parent / "assets" / "models" / "amussel_ssdlite"))
    ap.add_argument("--verifier", default=str(HERE.parent / "assets" / "models" / "amussel_ssdlite.verifier"))
    ap.add_argument("--data", action="append", default=[])
    ap.add_argument("--crops", action="append", default=[])
    ap.add_argument("--out")
    ap.add_argument("--name", default="amussel_ssdlite.verifier")
    ap.add_argument("--all-splits", action="store_true", help="eval: score every frame, not only the test split")
    args = ap.parse_args()
    v = json.loads(Path(args.config).read_text())
    torch.set_num_threads(v["train"]["threads"])
    if args.command == "mine":
        mine(args, v)
    elif args.command == "train":
        train(args, v, json.loads(Path(args.detector + ".json").read_text()))
    else:
        evaluate(args, v)


if __name__ == "__main__":
    main()
