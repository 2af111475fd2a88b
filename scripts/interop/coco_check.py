"""Checks a `lagoon dataset` directory's COCO files and `lagoon eval-vision` detections with
pycocotools (the venv's pinned version; run by the Rust tests, see camera/README.md).

  coco_check.py ground-truth DATASET
      Every file in DATASET/coco loads (COCO.info() too); annotation ids start at 1 and are
      unique across the files; each file's plain (non-crowd) annotations scored as
      detections (score 1) against the file give AP50 and AP 1.000.
  coco_check.py score DATASET DETECTIONS
      pycocotools' AP50 of each source in DETECTIONS/sources.json (written by
      `lagoon eval-vision --detections-out DETECTIONS`) against DATASET/coco/evaluation.json
      on the images that source ran on.

Prints one JSON object on the last line; exits non-zero when a check fails.
"""

import contextlib
import json
import sys
from pathlib import Path

from pycocotools.coco import COCO
from pycocotools.cocoeval import COCOeval


def quiet():
    """pycocotools prints progress and tables on stdout; keep stdout for the JSON result."""
    return contextlib.redirect_stdout(sys.stderr)


def ap(gt, results, image_ids):
    """pycocotools' (AP@[.5:.95], AP50) of `results` on `image_ids`; None where the images
    hold no annotation that counts (pycocotools reports -1), 0 where there are no results."""
    if not results:
        counted = gt.getAnnIds(imgIds=image_ids, iscrowd=False)
        return (0.0, 0.0) if counted else (None, None)
    with quiet():
        dt = gt.loadRes(results)
        e = COCOeval(gt, dt, "bbox")
        e.params.imgIds = sorted(image_ids)
        e.evaluate()
        e.accumulate()
        e.summarize()
    ap_all, ap50 = float(e.stats[0]), float(e.stats[1])
    return (None if ap_all < 0 else ap_all, None if ap50 < 0 else ap50)


def fail(message):
    print(f"coco_check: {message}", file=sys.stderr)
    sys.exit(1)


def ground_truth(dataset):
    files = sorted((dataset / "coco").glob("*.json"))
    if not files:
        fail(f"no COCO files in {dataset / 'coco'}")
    out, training_ids = {}, []
    for path in files:
        with quiet():
            gt = COCO(str(path))
            gt.info()
        if not gt.dataset.get("licenses"):
            fail(f"{path}: no licenses")
        anns = gt.dataset["annotations"]
        ids = [a["id"] for a in anns]
        if len(set(ids)) != len(ids):
            fail(f"{path}: {len(ids)} annotations carry {len(set(ids))} ids")
        if ids and min(ids) < 1:
            fail(f"{path}: annotation id {min(ids)} < 1")
        if path.name.startswith("instances_"):
            training_ids += ids
        plain = [a for a in anns if not a["iscrowd"]]
        results = [
            {"image_id": a["image_id"], "category_id": a["category_id"], "bbox": a["bbox"], "score": 1.0}
            for a in plain
        ]
        per_image = {}
        for a in plain:
            per_image[a["image_id"]] = per_image.get(a["image_id"], 0) + 1
        ap_all, ap50 = ap(gt, results, gt.getImgIds())
        if plain and (ap_all != 1.0 or ap50 != 1.0):
            fail(f"{path}: the ground truth scored as detections gives AP {ap_all}, AP50 {ap50}")
        out[path.name] = {
            "images": len(gt.getImgIds()),
            "annotations": len(anns),
            "crowd": len(anns) - len(plain),
            "most_in_one_image": max(per_image.values(), default=0),
            "ap": ap_all,
            "ap50": ap50,
        }
    if len(set(training_ids)) != len(training_ids):
        fail("annotation ids repeat across the instances files")
    return out


def score(dataset, detections):
    index = json.loads((detections / "sources.json").read_text())
    truth = Path(index["ground_truth"])
    if not truth.is_absolute():
        fail(f"{detections / 'sources.json'}: ground truth {truth} is not an absolute path")
    if truth.resolve() != (dataset / "coco" / "evaluation.json").resolve():
        fail(f"{detections / 'sources.json'} names {truth}, not {dataset}'s evaluation.json")
    with quiet():
        gt = COCO(str(truth))
    out = {}
    for source, image_ids in index["image_ids"].items():
        results = json.loads((detections / f"{source}.json").read_text())
        _, ap50 = ap(gt, results, image_ids)
        out[source] = {
            "images": len(image_ids),
            "detections": len(results),
            "caps": len(gt.getAnnIds(imgIds=image_ids, iscrowd=False)),
            "ap50": ap50,
        }
    return out


def main(argv):
    if len(argv) == 3 and argv[1] == "ground-truth":
        out = ground_truth(Path(argv[2]))
    elif len(argv) == 4 and argv[1] == "score":
        out = score(Path(argv[2]), Path(argv[3]))
    else:
        fail(__doc__)
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv)
