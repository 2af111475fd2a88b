"""Checks that a `lagoon dataset` directory loads as an Ultralytics YOLO dataset: resolves
data.yaml the way Ultralytics' `check_det_dataset` does (the `path` root, each split's
entry relative to it), lists each split's images as its `get_img_files` does, finds every
label by its `img2label_paths` rule (the last `/images/` of the image path replaced by
`/labels/`, the extension by `.txt`) and checks each label against the dataset's COCO
instances file. Run by the Rust tests, from a working directory other than the dataset's.

  yolo_check.py DATASET/data.yaml

Prints one JSON object on the last line; exits non-zero when a check fails.
"""

import glob
import json
import os
import sys
from pathlib import Path

import yaml

# Ultralytics' image suffixes (ultralytics.data.utils.IMG_FORMATS).
IMG_FORMATS = {"avif", "bmp", "dng", "heic", "heif", "jp2", "jpeg", "jpeg2000", "jpg", "mpo", "png", "tif", "tiff", "webp"}


def fail(message):
    print(f"yolo_check: {message}", file=sys.stderr)
    sys.exit(1)


def img2label_paths(img_paths):
    """Ultralytics' rule: /images/ → /labels/ (last occurrence), extension → .txt."""
    sa, sb = f"{os.sep}images{os.sep}", f"{os.sep}labels{os.sep}"
    return [sb.join(x.rsplit(sa, 1)).rsplit(".", 1)[0] + ".txt" for x in img_paths]


def img_files(p):
    """Ultralytics' get_img_files for one directory or list file."""
    p = Path(p)
    if p.is_dir():
        f = glob.glob(str(p / "**" / "*.*"), recursive=True)
    elif p.is_file():
        parent = str(p.parent) + os.sep
        lines = p.read_text().strip().splitlines()
        f = [x.replace("./", parent) if x.startswith("./") else x for x in lines]
    else:
        fail(f"{p} does not exist")
    return sorted(x.replace("/", os.sep) for x in f if x.rpartition(".")[-1].lower() in IMG_FORMATS)


def main(argv):
    if len(argv) != 2:
        fail(__doc__)
    data_yaml = Path(argv[1])
    data = yaml.safe_load(data_yaml.read_text())
    for key in ("path", "train", "val", "test", "names"):
        if key not in data:
            fail(f"{data_yaml}: no {key!r}")
    # check_det_dataset: a relative `path` that does not exist resolves against
    # Ultralytics' datasets directory, one that does against the working directory.
    path = Path(data["path"])
    if not path.is_absolute():
        fail(f"{data_yaml}: path {path} is relative, so it depends on the working directory")
    if path.resolve() != data_yaml.parent.resolve():
        fail(f"{data_yaml}: path {path} is not the directory data.yaml is in")
    names = data["names"]
    if not isinstance(names, dict) or sorted(names) != list(range(len(names))):
        fail(f"{data_yaml}: names {names!r} are not a class index → name map")

    dataset = data_yaml.parent
    instances = {}
    for split in ("train", "val", "test"):
        coco = json.loads((dataset / "coco" / f"instances_{split}.json").read_text())
        sizes = {im["id"]: (im["width"], im["height"]) for im in coco["images"]}
        by_file = {im["file_name"]: [] for im in coco["images"]}
        file_of = {im["id"]: im["file_name"] for im in coco["images"]}
        for a in coco["annotations"]:
            by_file[file_of[a["image_id"]]].append((a["bbox"], sizes[a["image_id"]]))
        instances[split] = by_file

    out, seen = {}, set()
    for split in ("train", "val", "test"):
        images = img_files((path / data[split]).resolve())
        labels = img2label_paths(images)
        expected = set(instances[split])
        found = {str(Path(i).relative_to(dataset.resolve())) for i in images}
        if found != expected:
            fail(f"{split}: images {sorted(found ^ expected)[:5]} differ from instances_{split}.json")
        boxes = 0
        for image, label in zip(images, labels):
            if not os.path.isfile(label):
                fail(f"{image}: no label file {label}")
            lines = [l.split() for l in Path(label).read_text().splitlines() if l.strip()]
            rel = str(Path(image).relative_to(dataset.resolve()))
            want = instances[split][rel]
            if len(lines) != len(want):
                fail(f"{label}: {len(lines)} boxes, the COCO file has {len(want)}")
            for line, ((x, y, w, h), (iw, ih)) in zip(lines, want):
                if len(line) != 5 or int(line[0]) not in names:
                    fail(f"{label}: bad line {' '.join(line)}")
                got = [float(v) for v in line[1:]]
                if not all(0.0 <= v <= 1.0 for v in got):
                    fail(f"{label}: {got} outside [0, 1]")
                ref = [(x + w / 2) / iw, (y + h / 2) / ih, w / iw, h / ih]
                if max(abs(a - b) for a, b in zip(got, ref)) > 1e-5:
                    fail(f"{label}: {got} is not the COCO box {ref}")
            boxes += len(lines)
            seen.add(rel)
        out[split] = {"images": len(images), "labels": len(labels), "boxes": boxes}
    manifest = json.loads((dataset / "manifest.json").read_text())
    frames = {r["image"] for r in manifest["records"]}
    if frames != seen:
        fail(f"the splits hold {len(seen)} images, the manifest {len(frames)}")
    out["names"] = names
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv)
