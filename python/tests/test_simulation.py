"""`lagoon.Scenario`, `lagoon.Simulation`: stepping, poses, batteries, commands, frames, errors."""

from __future__ import annotations

import numpy as np
import pytest

import lagoon
from conftest import REPO


def test_stepping_poses_and_batteries():
    sim = lagoon.Simulation(lagoon.Scenario.default())
    assert sim.body_names == ["apad1", "amussel1"]
    sim.hold_station()
    sim.step(50)
    assert sim.time_s == pytest.approx(0.5, abs=1e-6)
    poses = sim.poses()
    assert poses.shape == (2, 7) and poses.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(poses[:, 3:], axis=1), 1.0, atol=1e-5)
    # The default scenario's aMussel floats 4.5 m north of the aPad.
    assert poses[1, 1] == pytest.approx(4.5, abs=0.1)
    assert sim.velocities().shape == (2, 6)
    batteries = sim.batteries()
    assert batteries["apad"].shape == (1,) and batteries["amussel"].shape == (1, 2)
    assert 0.9 < batteries["apad"][0] <= 1.0


def test_a_velocity_command_moves_the_apad_forward():
    sim = lagoon.Simulation(lagoon.Scenario.default())
    sim.command(1, "velocity_through_water", nu=[0.3, 0.0, 0.0])
    sim.set_shutter(1, 0, True)
    sim.pan_to_dock(1, 1)
    sim.step(500)
    x, y = sim.poses()[0, :2]
    assert x > 0.5 and abs(y) < 0.3, (x, y)


def test_a_loiter_brings_the_apad_back_into_its_watch_circle():
    sim = lagoon.Simulation(lagoon.Scenario.default())
    start = sim.poses()[0, :2].copy()
    sim.command(1, "velocity_through_water", nu=[0.3, 0.0, 0.0])
    sim.step(1000)
    away = float(np.linalg.norm(sim.poses()[0, :2] - start))
    assert away > 1.5, away
    assert "loiter" in lagoon.PRIMITIVES
    sim.command(1, "loiter", target_m=[float(start[0]), float(start[1])], radius_m=1.0, speed_m_s=0.3)
    sim.step(3000)
    back = float(np.linalg.norm(sim.poses()[0, :2] - start))
    # Returned to within a quarter of the radius, then drifting inside the circle.
    assert back < 1.0, (away, back)


def test_same_seed_same_run_and_frames():
    scenario = lagoon.Scenario.default()
    a, b = lagoon.Simulation(scenario, seed=5), lagoon.Simulation(scenario, seed=5)
    for sim in (a, b):
        sim.hold_station()
        sim.step(100)
    np.testing.assert_array_equal(a.poses(), b.poses())
    image_a, labels_a = a.render("rgb", ground_truth=True)
    image_b, labels_b = b.render("rgb", ground_truth=True)
    assert image_a.shape == (480, 640, 3) and image_a.dtype == np.uint8
    np.testing.assert_array_equal(image_a, image_b)
    assert labels_a == labels_b
    # The default scenario's aMussel is out of view at the start: no cap in the labels.
    assert labels_a is not None and labels_a["caps"] == []
    ir = a.render("ir")
    assert ir.shape == (480, 640) and ir.dtype == np.uint8


def test_errors_carry_the_cli_message(tmp_path, lagoon_cli):
    broken = tmp_path / "broken.ron"
    broken.write_text((REPO / "assets/scenarios/dock-calm.ron").read_text().replace("dt_s", "dt_ss", 1))
    with pytest.raises(lagoon.LagoonError) as raised:
        lagoon.Scenario.load(str(broken))
    cli = lagoon_cli("run", "--scenario", str(broken), "--seconds", "1", check=False)
    assert cli.returncode == 1
    assert cli.stderr.strip() == f"error: {raised.value}"
    with pytest.raises(ValueError, match="primitive must be one of"):
        lagoon.Simulation(lagoon.Scenario.default()).command(1, "fly")
    with pytest.raises(ValueError, match='sensor must be "rgb" or "ir"'):
        lagoon.Simulation(lagoon.Scenario.default()).render("uv")


def test_stepping_releases_the_gil():
    import threading
    import time

    sim = lagoon.Simulation(lagoon.Scenario.default())
    sim.hold_station()
    # Enough steps for a quarter of a second on this machine, however fast it is.
    t0 = time.perf_counter()
    sim.step(1000)
    steps = max(3000, int(0.25 * 1000 / (time.perf_counter() - t0)))
    started, span = threading.Event(), {}

    def run():
        started.set()
        t0 = time.perf_counter()
        sim.step(steps)
        span["step"] = (t0, time.perf_counter())

    worker = threading.Thread(target=run)
    worker.start()
    started.wait()
    ticks = []
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    t0, t1 = span["step"]
    during = [t for t in ticks if t0 < t < t1]
    # Held, the GIL would stop this thread for the whole step; released, it ticks along.
    assert t1 - t0 > 0.05 and len(during) >= 10, (t1 - t0, len(during))


def test_rendering_prints_no_error_line_on_a_headless_machine():
    """Mesa's device-select layer complains about XDG_RUNTIME_DIR unless the package turns
    it off, as the ``lagoon`` command does."""
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("XDG_RUNTIME_DIR", "NODEVICE_SELECT")}
    code = "import lagoon; lagoon.Simulation(lagoon.Scenario.default(), seed=1).render('rgb')"
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    errors = [l for l in done.stderr.splitlines() if l.lower().startswith("error")]
    assert errors == [], done.stderr
