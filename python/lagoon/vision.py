"""The docking vision on NumPy frames: the SSD detector, the hue/CLAHE thresholder and the
EKF fusion tracker (``lagoon_camera::vision``). Frames are raw sideways 640 × 480 Kinect
frames as :meth:`lagoon.Simulation.render` and :class:`lagoon.DetectorDataset` give them:
``H × W × 3`` uint8 RGB, or ``H × W`` uint8 IR."""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from . import _lagoon

__all__ = ["Detection", "Track", "Detector", "HueThresholder", "Tracker"]

HEIGHT, WIDTH = 480, 640


class Detection(NamedTuple):
    """A find: ``box`` ``(x0, y0, x1, y1)`` in raw-frame pixels, ``score`` in [0, 1] (1 for
    the thresholder), ``centre`` ``(e_x, e_y)`` in normalised upright image coordinates
    (−1..1, x right, y down)."""

    box: tuple[float, float, float, float]
    score: float
    centre: tuple[float, float]


class Track(NamedTuple):
    """The tracker's estimate: position ``(e_x, e_y)``, velocity (units/s), position
    variance (units²)."""

    position: tuple[float, float]
    velocity: tuple[float, float]
    variance: tuple[float, float]


def _pixels(frame: np.ndarray) -> tuple[bytes, int]:
    frame = np.asarray(frame)
    if frame.dtype != np.uint8:
        raise ValueError(f"a frame must be uint8, got {frame.dtype}")
    if frame.shape == (HEIGHT, WIDTH, 3):
        channels = 3
    elif frame.shape in ((HEIGHT, WIDTH), (HEIGHT, WIDTH, 1)):
        channels = 1
    else:
        raise ValueError(
            f"a frame must be {HEIGHT} × {WIDTH} × 3 (RGB) or {HEIGHT} × {WIDTH} (IR), got {frame.shape}"
        )
    return np.ascontiguousarray(frame).tobytes(), channels


def _detection(d: tuple) -> Detection:
    box, score, centre = d
    return Detection(tuple(box), score, tuple(centre))  # type: ignore[arg-type]


class Detector:
    """The committed ONNX SSDLite detector with its verifier (``assets/models/``), through
    the ONNX Runtime of the repository's ``.venv`` (or ``ORT_DYLIB_PATH``)."""

    def __init__(self, model: str | None = None, threads: int = 1, library: str | None = None) -> None:
        self._inner = _lagoon.Detector(model, threads, library)

    @property
    def score_threshold(self) -> float:
        return self._inner.score_threshold

    def detect(self, frame: np.ndarray) -> list[Detection]:
        """Caps in an RGB or IR frame, best first (after the cap-width prior, NMS and the
        verifier)."""
        pixels, channels = _pixels(frame)
        return [_detection(d) for d in self._inner.detect(pixels, channels)]


class HueThresholder:
    """The hue/CLAHE thresholder of the RGB camera (default settings, as the docking loop
    runs it by day)."""

    def __init__(self) -> None:
        self._inner = _lagoon.HueThresholder()

    def detect(self, frame: np.ndarray) -> Detection | None:
        """The cap in an RGB frame: the largest red blob the filters keep, or ``None``."""
        pixels, channels = _pixels(frame)
        if channels != 3:
            raise ValueError("the hue thresholder needs an RGB frame")
        found = self._inner.detect(pixels)
        return None if found is None else _detection(found)


def _centre(find: Detection | Sequence[float] | None) -> tuple[float, float] | None:
    if find is None:
        return None
    if isinstance(find, Detection):
        return find.centre
    e_x, e_y = find
    return (float(e_x), float(e_y))


class Tracker:
    """The EKF fusion tracker with the heuristics of Table 2.2's ``parameters``
    (``"calm"`` or ``"turbulent"``)."""

    def __init__(self, parameters: str = "calm") -> None:
        self._inner = _lagoon.Tracker(parameters)

    @property
    def tracking(self) -> bool:
        """Whether the filter holds a state."""
        return self._inner.tracking

    def flush(self) -> None:
        """Forgets the state: the next find starts a new track."""
        self._inner.flush()

    def step(
        self,
        time_s: float,
        hue: Detection | Sequence[float] | None = None,
        detector: Detection | Sequence[float] | None = None,
        pan_moving: bool = False,
    ) -> Track | None:
        """Advances to ``time_s`` (non-decreasing) with the thresholder's and the
        detector's finds (a :class:`Detection` or ``(e_x, e_y)``); the estimate when the
        heuristics allow one."""
        out = self._inner.step(time_s, _centre(hue), _centre(detector), pan_moving)
        if out is None:
            return None
        position, velocity, variance = out
        return Track(tuple(position), tuple(velocity), tuple(variance))  # type: ignore[arg-type]
