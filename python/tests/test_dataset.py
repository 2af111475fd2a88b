"""`lagoon.DetectorDataset` against `lagoon dataset`, and under a PyTorch DataLoader."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
import torch.utils.data

import lagoon


def test_frames_are_the_pngs_and_records_of_lagoon_dataset(tmp_path, lagoon_cli):
    seed, frames = 11, 6
    lagoon_cli("dataset", "--frames", str(frames), "--seed", str(seed), "--out", str(tmp_path))
    seen = 0
    for image, boxes, metadata in lagoon.DetectorDataset(seed, frames):
        index = metadata["index"]
        assert index == seen
        png = lagoon.read_png(str(tmp_path / metadata["image"]))
        assert image.dtype == np.uint8 and image.shape == png.shape
        np.testing.assert_array_equal(image, png)
        record = json.loads((tmp_path / f"records/{index:06}.json").read_text())
        # On disk the record also lists the frame's files with their FNV-1a fingerprints.
        files = record.pop("files")
        assert metadata == record
        assert [f["path"] for f in files][0] == metadata["image"]
        for f in files:
            assert f["fingerprint"] == fnv1a((tmp_path / f["path"]).read_bytes()), f
        # The boxes are the YOLO file's caps.
        yolo = (tmp_path / metadata["image"].replace("images/", "labels/", 1)).with_suffix(".txt")
        assert len(boxes) == len(yolo.read_text().splitlines())
        seen += 1
    assert seen == frames


def test_a_scenario_dataset_matches_lagoon_dataset_scenario(tmp_path, lagoon_cli):
    path = "assets/scenarios/dock-calm.ron"
    lagoon_cli("dataset", "--scenario", path, "--frames", "2", "--seed", "3", "--out", str(tmp_path))
    from conftest import REPO

    dataset = lagoon.DetectorDataset(3, 2, scenario=str(REPO / path))
    for image, _, metadata in dataset:
        np.testing.assert_array_equal(image, lagoon.read_png(str(tmp_path / metadata["image"])))


def fnv1a(data: bytes) -> str:
    """64-bit FNV-1a, as `lagoon_output::fingerprint` writes it."""
    h = 0xCBF29CE484222325
    for byte in data:
        h = ((h ^ byte) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def digest(image) -> str:
    return hashlib.sha256(np.ascontiguousarray(image).tobytes()).hexdigest()


def test_a_dataloader_with_two_workers_yields_every_frame_once():
    dataset = lagoon.DetectorDataset(seed=4, frames=20)
    alone = {m["index"]: digest(image) for image, _, m in dataset}
    # This process has rendered already (above): its workers start from a fork server.
    loader = torch.utils.data.DataLoader(
        dataset, batch_size=None, num_workers=2, multiprocessing_context="forkserver"
    )
    indices, digests = [], {}
    for image, boxes, metadata in loader:
        assert isinstance(image, torch.Tensor) and image.dtype == torch.uint8
        indices.append(int(metadata["index"]))
        digests[int(metadata["index"])] = digest(image.numpy())
    assert sorted(indices) == list(range(20))
    assert digests == alone


def test_bad_arguments():
    with pytest.raises(ValueError, match="frames must be in"):
        lagoon.DetectorDataset(1, 0)
