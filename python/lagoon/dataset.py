"""``DetectorDataset``: the labelled frames of ``lagoon dataset``, rendered on the fly."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from typing import Any

import numpy as np

from . import _lagoon, frame_array
from ._lagoon import Scenario

try:  # PyTorch is optional: without it the dataset is a plain iterable.
    from torch.utils.data import IterableDataset as _Base
    from torch.utils.data import get_worker_info
except ImportError:  # pragma: no cover - exercised only without torch
    _Base = object  # type: ignore[assignment, misc]

    def get_worker_info() -> Any:  # type: ignore[misc]
        return None


def boxes_of(record: dict[str, Any]) -> np.ndarray:
    """``K × 4`` float32 boxes ``[x0, y0, x1, y1]`` (raw-frame pixels) of the caps the
    dataset labels for training: the visible ones with a box, as its YOLO files list them."""
    caps = record["labels"]["caps"]
    boxes = [c["bbox_px"] for c in caps if c["visible"] and c["bbox_px"] is not None]
    return np.asarray(boxes, dtype=np.float32).reshape(-1, 4)


class DetectorDataset(_Base):  # type: ignore[misc, valid-type]
    """Frames ``0..frames`` of the detector dataset of ``seed``, as ``(image, boxes,
    metadata)``: ``image`` the raw frame (``H × W × 3`` RGB or ``H × W`` IR uint8, the
    pixels of the PNG ``lagoon dataset --seed S`` writes, byte for byte), ``boxes`` from
    :func:`boxes_of`, ``metadata`` the frame's record (``records/NNNNNN.json``: index,
    split, sensor, noise seed, scene parameters, every cap's label; without the ``files``
    a record on disk lists, as nothing is written).

    ``scenario`` (a :class:`lagoon.Scenario` or a path) randomises around a scenario's
    world as ``lagoon dataset --scenario`` does. Frames are rendered as they are read, in
    index order, ``renderers`` at once (default 2, one per worker under a ``DataLoader``).
    In a PyTorch ``DataLoader`` with several workers, worker ``k`` of ``N`` renders the
    frames ``i`` with ``i mod N = k``, so every frame comes once. Nothing is rendered before
    iteration, so forked workers start clean; a process that has rendered already (or
    docked, or run the detector) should start them with ``multiprocessing_context=
    "forkserver"`` (the dataset pickles; a scenario given by path is loaded again there).
    """

    def __init__(
        self,
        seed: int,
        frames: int,
        scenario: Scenario | str | os.PathLike | None = None,
        renderers: int | None = None,
    ) -> None:
        self.scenario_path = None
        if isinstance(scenario, (str, os.PathLike)):
            self.scenario_path = os.fspath(scenario)
            scenario = Scenario.load(self.scenario_path)
        if not 1 <= frames <= 10_000_000:
            raise ValueError(f"frames must be in 1..=10000000, got {frames}")
        self.seed = seed
        self.frames = frames
        self.scenario = scenario
        self.renderers = renderers

    def __len__(self) -> int:
        return self.frames

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        if self.scenario_path is not None:
            state["scenario"] = None  # loaded again from the path where it is unpickled
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        if self.scenario_path is not None:
            self.scenario = Scenario.load(self.scenario_path)

    def __iter__(self) -> Iterator[tuple[np.ndarray, np.ndarray, dict[str, Any]]]:
        info = get_worker_info()
        start, step = (0, 1) if info is None else (info.id, info.num_workers)
        renderers = self.renderers or (2 if info is None else 1)
        stream = _lagoon.DatasetStream(
            self.seed, self.frames, self.scenario, start, step, renderers
        )
        try:
            for frame, record in stream:
                metadata = json.loads(record)
                yield frame_array(frame), boxes_of(metadata), metadata
        finally:
            stream.close()
