"""Type stubs of the Rust extension ``lagoon._lagoon`` (see ``python/src/``)."""

from typing import Any, Iterator, TypedDict

Frame = tuple[bytearray, int, int, int]
"""Row-major pixels (RGB8 or L8), height, width, channels."""

class LagoonError(RuntimeError):
    """An error of the Lagoon library, with the message the ``lagoon`` command prints."""

def read_png(path: str) -> Frame:
    """An 8-bit RGB or grey PNG as a frame."""

class Scenario:
    """A validated scenario file (``Scenario(...)`` in RON)."""

    @staticmethod
    def load(path: str) -> Scenario:
        """Reads and validates the scenario at ``path``; errors name ``file:line:column``."""
    @staticmethod
    def default() -> Scenario:
        """The built-in docking scenario of ``lagoon dock`` (``assets/scenarios/dock-calm.ron``)."""
    @property
    def name(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def origin(self) -> str: ...
    @property
    def dt_s(self) -> float: ...
    @property
    def duration_s(self) -> float: ...

class Simulation:
    def __init__(self, scenario: Scenario, seed: int | None = None) -> None: ...
    def step(self, n: int = 1) -> None: ...
    @property
    def time_s(self) -> float: ...
    @property
    def dt_s(self) -> float: ...
    @property
    def body_names(self) -> list[str]: ...
    def poses(self) -> list[list[float]]: ...
    def velocities(self) -> list[list[float]]: ...
    def ids(self) -> tuple[list[int], list[int]]: ...
    def batteries(self) -> tuple[list[float], list[list[float]]]: ...
    def command(
        self,
        apad_id: int,
        primitive: str,
        *,
        nu: list[float] | None = None,
        tau: list[float] | None = None,
        target_m: list[float] | None = None,
        heading_rad: float = 0.0,
        speed_m_s: float = 0.3,
        victory_radius_m: float = 0.5,
        from_m: list[float] | None = None,
    ) -> None: ...
    def hold_station(self) -> None: ...
    def set_shutter(self, apad_id: int, dock: int, closed: bool) -> None: ...
    def pan_to_dock(self, apad_id: int, dock: int) -> None: ...
    def render(
        self, sensor: str = "rgb", ground_truth: bool = False, apad: int = 0
    ) -> tuple[Frame, str | None]: ...

class DatasetStream(Iterator[tuple[Frame, str]]):
    def __init__(
        self,
        seed: int,
        frames: int,
        scenario: Scenario | None = None,
        start: int = 0,
        step: int = 1,
        renderers: int = 2,
    ) -> None: ...
    def __iter__(self) -> DatasetStream: ...
    def __next__(self) -> tuple[Frame, str]: ...
    def close(self) -> None: ...

Box = tuple[list[float], float, list[float]]

class Detector:
    def __init__(
        self, model: str | None = None, threads: int = 1, library: str | None = None
    ) -> None: ...
    def detect(self, pixels: bytes, channels: int) -> list[Box]: ...
    @property
    def score_threshold(self) -> float: ...

class HueThresholder:
    def __init__(self) -> None: ...
    def detect(self, rgb: bytes) -> Box | None: ...

class Tracker:
    def __init__(self, parameters: str = "calm") -> None: ...
    def step(
        self,
        time_s: float,
        hue: tuple[float, float] | None = None,
        detector: tuple[float, float] | None = None,
        pan_moving: bool = False,
    ) -> tuple[list[float], list[float], list[float]] | None: ...
    @property
    def tracking(self) -> bool: ...
    def flush(self) -> None: ...

class Tick(TypedDict):
    time_s: float
    tracked: tuple[list[float], list[float], list[float]] | None
    threshold: list[float] | None
    detector: list[float] | None
    pan_moving: bool
    in_slot: bool
    captured: bool
    controller_nu: list[float] | None
    controller_close: bool
    frame: Frame | None
    done: bool
    phase: str
    distance_m: float

class DockingCore:
    def __init__(self, scenario: Scenario, detector: bool | None = None) -> None: ...
    @property
    def sensor(self) -> str: ...
    @property
    def max_time_s(self) -> float: ...
    def reset(self, seed: int, with_frame: bool = False) -> Tick: ...
    def step(self, nu: list[float] | None, close: bool, with_frame: bool = False) -> Tick: ...

