"""Lagoon from Python: scenarios, stepping, rendered Kinect frames as NumPy arrays, a
streaming detector dataset, the vision pipeline and a Gymnasium docking environment.

Everything runs the testbed's own Rust code (rapier physics, the wgpu renderer on
lavapipe, OpenCV and ONNX Runtime vision, the docking controller); stepping, rendering and
the vision release the GIL. Errors of the library are raised as :class:`LagoonError` with
the message the ``lagoon`` command prints.

``lagoon.DetectorDataset`` (PyTorch-aware) and ``lagoon.gym`` (Gymnasium) are imported on
first use, so ``import lagoon`` needs neither torch nor gymnasium.
"""

from __future__ import annotations

import importlib
import json
import os
from typing import Any

import numpy as np

# Mesa's device-select Vulkan layer prints "error: XDG_RUNTIME_DIR is invalid" on headless
# machines; the renderer picks its adapter itself, as the `lagoon` command does.
os.environ.setdefault("NODEVICE_SELECT", "1")

from . import _lagoon  # noqa: E402
from ._lagoon import LagoonError, Scenario
from . import vision

__all__ = [
    "LagoonError",
    "Scenario",
    "Simulation",
    "DetectorDataset",
    "frame_array",
    "read_png",
    "vision",
    "gym",
]

PRIMITIVES = (
    "idle",
    "wrench",
    "velocity",
    "velocity_through_water",
    "goto",
    "hold",
    "loiter",
    "line_follow",
)


def frame_array(frame: tuple[bytearray, int, int, int]) -> np.ndarray:
    """A frame from the extension as a writable ``uint8`` array: ``H × W × 3`` (RGB) or
    ``H × W`` (IR), the raw sideways 640 × 480 Kinect frame."""
    pixels, height, width, channels = frame
    array = np.frombuffer(pixels, dtype=np.uint8)
    return array.reshape(height, width) if channels == 1 else array.reshape(height, width, channels)


def read_png(path: str) -> np.ndarray:
    """An 8-bit RGB or grey PNG (as ``lagoon dataset`` writes its frames) as an array shaped
    like :func:`frame_array`'s."""
    return frame_array(_lagoon.read_png(path))


class Simulation:
    """A running scenario: the water world, its aPads, aMussels and objects.

    ``Simulation(scenario, seed)`` builds the world of ``scenario`` (a :class:`Scenario`)
    with ``seed`` (default: the scenario's own): the same seed gives the same run, bit for
    bit.
    """

    def __init__(self, scenario: Scenario, seed: int | None = None) -> None:
        self._sim = _lagoon.Simulation(scenario, seed)
        self.apad_ids, self.amussel_ids = self._sim.ids()

    def step(self, n: int = 1) -> None:
        """Advances ``n`` fixed steps of ``dt_s`` (vessels act, then the world integrates)."""
        self._sim.step(n)

    @property
    def time_s(self) -> float:
        """Simulated time (s)."""
        return self._sim.time_s

    @property
    def dt_s(self) -> float:
        """The fixed physics step (s)."""
        return self._sim.dt_s

    @property
    def body_names(self) -> list[str]:
        """Logged bodies: aPads (``apad<id>``), aMussels (``amussel<id>``), then objects."""
        return self._sim.body_names

    def poses(self) -> np.ndarray:
        """``N × 7`` float32: ``[x, y, z, qx, qy, qz, qw]`` of every body of
        :attr:`body_names` (m, world ENU: x east, y north, z up; unit quaternion)."""
        return np.asarray(self._sim.poses(), dtype=np.float32).reshape(-1, 7)

    def velocities(self) -> np.ndarray:
        """``N × 6`` float32: ``[vx, vy, vz, wx, wy, wz]`` of every body (m/s, rad/s, world)."""
        return np.asarray(self._sim.velocities(), dtype=np.float32).reshape(-1, 6)

    def batteries(self) -> dict[str, np.ndarray]:
        """``{"apad": (A,) state of charge, "amussel": (M × 2) primary and secondary cell
        levels}``, all 0..1, in the order of :attr:`apad_ids` and :attr:`amussel_ids`."""
        apads, amussels = self._sim.batteries()
        return {
            "apad": np.asarray(apads, dtype=np.float32),
            "amussel": np.asarray(amussels, dtype=np.float32).reshape(-1, 2),
        }

    def command(self, apad_id: int, primitive: str, **params: Any) -> None:
        """Gives aPad ``apad_id`` a motion primitive, one of :data:`PRIMITIVES`:

        - ``"idle"``; ``"wrench"`` (``tau=[X, Y, N]``, N, N, N·m);
        - ``"velocity"`` / ``"velocity_through_water"`` (``nu=[u, v, r]``, body frame,
          m/s, m/s, rad/s; over ground or through the water as the speed log estimates it);
        - ``"goto"`` (``target_m=[x, y]``, ``speed_m_s``, ``victory_radius_m``);
        - ``"hold"`` (``target_m``, ``heading_rad``);
        - ``"loiter"`` (``target_m``, ``radius_m``, ``speed_m_s``: thrusters off inside the
          watch circle, back to a quarter of its radius once outside);
        - ``"line_follow"`` (``from_m``, ``target_m``, ``speed_m_s``, ``victory_radius_m``).
        """
        self._sim.command(apad_id, primitive, **params)

    def hold_station(self) -> None:
        """Every aPad holds the position and heading it believes it has."""
        self._sim.hold_station()

    def set_shutter(self, apad_id: int, dock: int, closed: bool) -> None:
        """Commands the shutter of dock ``dock`` (0..3) of aPad ``apad_id`` closed or open."""
        self._sim.set_shutter(apad_id, dock, closed)

    def pan_to_dock(self, apad_id: int, dock: int) -> None:
        """Turns aPad ``apad_id``'s pan-mounted Kinect towards dock ``dock`` (0..3)."""
        self._sim.pan_to_dock(apad_id, dock)

    def render(
        self, sensor: str = "rgb", ground_truth: bool = False, apad: int = 0
    ) -> np.ndarray | tuple[np.ndarray, dict[str, Any] | None]:
        """Renders the Kinect of the ``apad``-th aPad with the scenario's camera conditions:
        ``sensor="rgb"`` gives an ``H × W × 3`` uint8 array, ``"ir"`` an ``H × W`` one (the
        raw sideways 640 × 480 frame). With ``ground_truth`` it returns ``(image, labels)``,
        the labels as ``lagoon dataset`` records them (every cap in view: boxes in raw
        pixels, visibility, distance, bearing), ``None`` when no cap is in view."""
        frame, labels = self._sim.render(sensor, ground_truth, apad)
        image = frame_array(frame)
        if not ground_truth:
            return image
        return image, None if labels is None else json.loads(labels)


def __getattr__(name: str) -> Any:
    if name == "DetectorDataset":
        from .dataset import DetectorDataset

        return DetectorDataset
    if name == "gym":
        return importlib.import_module(".gym", __name__)
    raise AttributeError(f"module 'lagoon' has no attribute {name!r}")
