"""`lagoon.vision` on dataset frames: the detector and the thresholder find labelled caps;
the tracker follows finds."""

from __future__ import annotations

import pytest

import lagoon
from lagoon.vision import Detection, Detector, HueThresholder, Tracker


def overlaps(box, label) -> bool:
    x0, y0, x1, y1 = box
    a0, b0, a1, b1 = label
    return x0 < a1 and a0 < x1 and y0 < b1 and b0 < y1


def test_detector_and_thresholder_find_labelled_caps():
    detector, hue = Detector(), HueThresholder()
    hits = {"detector": 0, "hue": 0}
    labelled = 0
    for image, boxes, metadata in lagoon.DetectorDataset(seed=2, frames=24):
        found = detector.detect(image)
        assert all(isinstance(d, Detection) and d.score >= detector.score_threshold for d in found)
        if image.ndim != 3 or len(boxes) == 0:
            continue
        labelled += 1
        hits["detector"] += any(overlaps(d.box, b) for d in found for b in boxes)
        h = hue.detect(image)
        hits["hue"] += h is not None and any(overlaps(h.box, b) for b in boxes)
    assert labelled >= 5
    assert hits["detector"] >= labelled // 2, (hits, labelled)
    assert hits["hue"] >= 1, (hits, labelled)


def test_tracker_confirms_a_steady_find():
    tracker = Tracker("calm")
    track = None
    for k in range(10):
        track = tracker.step(0.1 * k, hue=(0.1, 0.2), detector=(0.1, 0.2))
    assert tracker.tracking and track is not None
    assert track.position == pytest.approx((0.1, 0.2), abs=1e-3)
    tracker.flush()
    assert not tracker.tracking
    with pytest.raises(ValueError):
        Tracker("choppy")
