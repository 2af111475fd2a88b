"""`lagoon.gym.DockingEnv`: Gymnasium's checker, determinism, and the project's own docking
controller docking through it."""

from __future__ import annotations

import numpy as np
from gymnasium.utils.env_checker import check_env

from lagoon.gym import DockingEnv


def test_check_env_passes():
    check_env(DockingEnv(), skip_render_check=True)


def test_check_env_passes_on_frames():
    check_env(DockingEnv(observation="frame", render_mode="rgb_array"))


def test_two_resets_with_one_seed_give_the_same_50_steps():
    env = DockingEnv(observation="frame")
    runs = []
    for _ in range(2):
        obs, info = env.reset(seed=42)
        steps = [(obs, info["controller_action"])]
        for _ in range(50):
            obs, reward, terminated, truncated, info = env.step(info["controller_action"])
            steps.append((obs, reward, info["controller_action"], info["phase"]))
            assert not (terminated or truncated)
        runs.append(steps)
    first, second = runs
    for a, b in zip(first, second):
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
    # The camera saw something change: not a constant observation.
    assert not np.array_equal(first[0][0], first[-1][0])


def test_the_docking_controller_docks_through_the_env():
    env = DockingEnv()
    obs, info = env.reset()
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(info["controller_action"])
        total += reward
        steps += 1
        if terminated or truncated:
            break
    assert info["result"] == "docked", info
    assert info["time_s"] < env.max_time_s
    # Progress from 4.5 m to the dock, and the capture reward.
    assert total > env.capture_reward + 3.0, total
    assert obs.shape == (16,) and obs.dtype == np.float32
