"""``DockingEnv``: the closed docking loop of ``lagoon dock`` as a Gymnasium environment.

Each step is one camera tick (0.1 s): the Kinect is rendered (RGB by day, IR at night) with
the scenario's camera conditions, the real vision (thresholder, SSD detector on its own
thread with its latency, fusion tracker) sees the frame, the agent's command drives the
aPad's speed controller and thrusters through the water for ten physics steps, and the
dock's prongs, shutter and slot sensor decide the capture. It is the loop of
``lagoon::closed_loop::DockingLoop`` with the agent's command in place of the docking
controller's; the controller still runs beside it, and its command is in
``info["controller_action"]`` (what ``lagoon dock`` would do: a policy that returns it
docks as ``lagoon dock`` does).

- Observation (``observation=``): ``"tracker"`` — float32 vector of what the aPad sensed
  (never the truth): ``[tracking, e_x, e_y, v_x, v_y, var_x, var_y, hue_found, hue_e_x,
  hue_e_y, detector_found, detector_e_x, detector_e_y, pan_moving, in_slot, captured]``
  (normalised upright image coordinates; 0 where absent); ``"frame"`` — the raw sideways
  Kinect frame, ``480 × 640 × 3`` uint8 (``× 1`` for IR at night).
- Action: float32 ``[u, v, r, shutter, hold]``: the body-frame speed reference ν* through
  the water (m/s, m/s, rad/s, each clipped to ±1), the chosen dock's shutter closed when
  ``shutter ≥ 0.5``, and ``hold ≥ 0.5`` to hold position at the navigation estimate
  instead (ν* ignored).
- Reward: progress, the decrease of the aPad's horizontal distance to the nearest aMussel
  this step (m; ground truth, used for the reward only), plus :attr:`capture_reward` at the
  capture.
- Termination: ``docked`` (the slot sensor reports the aMussel latched behind the closed
  shutter), ``lost`` (the docking supervisor gave up: the target was lost or the grasp
  missed); truncation: ``timeout`` at the scenario's ``duration_s``. ``info["result"]``
  names it.
- Seeding: ``reset(seed=s)`` runs the scenario with seed ``s`` (physics, sensor noise,
  camera conditions); ``reset()`` first runs the scenario's own seed, later ones a seed
  drawn from ``np_random``. Same seed and actions, same episode, bit for bit.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from . import _lagoon, frame_array
from ._lagoon import Scenario

__all__ = ["DockingEnv", "TRACKER_FIELDS"]

TRACKER_FIELDS = (
    "tracking",
    "e_x",
    "e_y",
    "v_x",
    "v_y",
    "var_x",
    "var_y",
    "hue_found",
    "hue_e_x",
    "hue_e_y",
    "detector_found",
    "detector_e_x",
    "detector_e_y",
    "pan_moving",
    "in_slot",
    "captured",
)

ACTION_LOW = np.array([-1.0, -1.0, -1.0, 0.0, 0.0], dtype=np.float32)
ACTION_HIGH = np.array([1.0, 1.0, 1.0, 1.0, 1.0], dtype=np.float32)


def _tracker_vector(tick: dict[str, Any]) -> np.ndarray:
    v = np.zeros(len(TRACKER_FIELDS), dtype=np.float32)
    if tick["tracked"] is not None:
        position, velocity, variance = tick["tracked"]
        v[0:7] = (1.0, *position, *velocity, *variance)
    if tick["threshold"] is not None:
        v[7:10] = (1.0, *tick["threshold"])
    if tick["detector"] is not None:
        v[10:13] = (1.0, *tick["detector"])
    v[13:16] = (tick["pan_moving"], tick["in_slot"], tick["captured"])
    return v


def controller_action(tick: dict[str, Any]) -> np.ndarray:
    """The docking controller's command of a tick as an action."""
    nu = tick["controller_nu"]
    hold = nu is None
    u, v, r = (0.0, 0.0, 0.0) if hold else nu
    return np.array([u, v, r, float(tick["controller_close"]), float(hold)], dtype=np.float32)


class DockingEnv(gymnasium.Env):
    """One docking attempt of ``scenario`` (a :class:`lagoon.Scenario`, a path, or
    ``None`` for the default calm scenario, ``assets/scenarios/dock-calm.ron``) per
    episode; see the module documentation. ``detector`` (default: the scenario's
    ``docking.detector``, as ``lagoon dock``) runs the SSD detector beside the thresholder."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    capture_reward = 10.0

    def __init__(
        self,
        scenario: Scenario | str | None = None,
        observation: str = "tracker",
        detector: bool | None = None,
        render_mode: str | None = None,
    ) -> None:
        if scenario is None:
            scenario = Scenario.default()
        elif isinstance(scenario, str):
            scenario = Scenario.load(scenario)
        if observation not in ("tracker", "frame"):
            raise ValueError(f'observation must be "tracker" or "frame", got {observation!r}')
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f'render_mode must be None or "rgb_array", got {render_mode!r}')
        self.scenario = scenario
        self.observation = observation
        self.render_mode = render_mode
        self._core = _lagoon.DockingCore(scenario, detector)
        channels = 3 if self._core.sensor == "rgb" else 1
        self._frame_shape = (480, 640, channels)
        if observation == "tracker":
            self.observation_space = spaces.Box(
                -np.inf, np.inf, shape=(len(TRACKER_FIELDS),), dtype=np.float32
            )
        else:
            self.observation_space = spaces.Box(0, 255, shape=self._frame_shape, dtype=np.uint8)
        self.action_space = spaces.Box(ACTION_LOW, ACTION_HIGH, dtype=np.float32)
        self._resets = 0
        self._distance = 0.0
        self._frame: np.ndarray | None = None
        self._done = True

    @property
    def max_time_s(self) -> float:
        """Episode length (s): the scenario's ``duration_s``."""
        return self._core.max_time_s

    def _wants_frame(self) -> bool:
        return self.observation == "frame" or self.render_mode == "rgb_array"

    def _observe(self, tick: dict[str, Any]) -> np.ndarray:
        if tick["frame"] is not None:
            frame = frame_array(tick["frame"]).reshape(self._frame_shape)
        else:
            frame = np.zeros(self._frame_shape, dtype=np.uint8)
        self._frame = frame if self._wants_frame() else None
        return _tracker_vector(tick) if self.observation == "tracker" else frame

    def _info(self, tick: dict[str, Any], result: str | None) -> dict[str, Any]:
        return {
            "time_s": tick["time_s"],
            "phase": tick["phase"],
            "controller_action": controller_action(tick),
            "distance_m": tick["distance_m"],
            "result": result,
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is None:
            seed = self.scenario.seed if self._resets == 0 else int(self.np_random.integers(2**63))
        self._resets += 1
        self.episode_seed = seed
        tick = self._core.reset(seed, self._wants_frame())
        self._distance = tick["distance_m"]
        self._done = tick["done"]
        return self._observe(tick), self._info(tick, None)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.clip(np.asarray(action, dtype=np.float32).reshape(5), ACTION_LOW, ACTION_HIGH)
        hold = bool(a[4] >= 0.5)
        nu = None if hold else [float(a[0]), float(a[1]), float(a[2])]
        tick = self._core.step(nu, bool(a[3] >= 0.5), self._wants_frame())
        distance = tick["distance_m"]
        reward = float(self._distance - distance)
        self._distance = distance
        docked = tick["captured"] or tick["phase"] == "Docked"
        lost = tick["done"] and tick["phase"].startswith("Failed")
        timeout = tick["done"] and not (docked or lost)
        if docked:
            reward += self.capture_reward
        result = "docked" if docked else "lost" if lost else "timeout" if timeout else None
        self._done = result is not None
        return self._observe(tick), reward, docked or lost, timeout, self._info(tick, result)

    def render(self) -> np.ndarray | None:
        """With ``render_mode="rgb_array"``: the last Kinect frame (raw sideways, as
        observed)."""
        return self._frame if self.render_mode == "rgb_array" else None
