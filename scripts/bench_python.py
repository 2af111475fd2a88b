"""Speed of the `lagoon` package against the `lagoon` command (BENCHMARKS.md, "Python
package"): `DockingEnv.step` against `lagoon bench dock`'s `rtf_dock`, `DetectorDataset`
against `lagoon dataset`'s frames per second. Speed is measured here, never asserted in a
test.

    .venv/bin/python scripts/bench_python.py [--lagoon target/release/lagoon] [--runs 2] [--frames 200]

Each run measures the command, then the package, on the same machine; the last line is a
JSON object with every figure and the ratios of the medians.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import lagoon
from lagoon.gym import DockingEnv

REPO = Path(__file__).resolve().parents[1]


def cli_rtf_dock(binary: Path) -> float:
    out = subprocess.run(
        [str(binary), "bench", "dock", "--json"], capture_output=True, text=True, check=True, cwd=REPO
    ).stdout
    return json.loads(out.strip().splitlines()[-1])["rtf_dock"]


def env_rtf_dock(env: DockingEnv) -> tuple[float, str]:
    """The default scenario docked through the env by the project's docking controller,
    as `lagoon bench dock` docks it (detector on, stopping at the capture): simulated time
    over the wall time of the steps."""
    obs, info = env.reset(seed=env.scenario.seed)
    start = time.perf_counter()
    while True:
        obs, reward, terminated, truncated, info = env.step(info["controller_action"])
        if terminated or truncated:
            break
    wall = time.perf_counter() - start
    return info["time_s"] / wall, info["result"]


def cli_dataset_fps(binary: Path, frames: int, seed: int) -> float:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run(
            [str(binary), "dataset", "--frames", str(frames), "--seed", str(seed), "--out", out],
            capture_output=True,
            check=True,
            cwd=REPO,
        )
        return frames / (time.perf_counter() - start)


def package_dataset_fps(frames: int, seed: int) -> float:
    start = time.perf_counter()
    n = sum(1 for _ in lagoon.DetectorDataset(seed, frames))
    assert n == frames
    return frames / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--lagoon", type=Path, default=REPO / "target/release/lagoon")
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--seed", type=int, default=9)
    args = parser.parse_args()
    env = DockingEnv()
    figures: dict[str, list[float]] = {k: [] for k in ("cli_rtf_dock", "env_rtf_dock", "cli_dataset_fps", "package_dataset_fps")}
    for run in range(args.runs):
        figures["cli_rtf_dock"].append(cli_rtf_dock(args.lagoon))
        rtf, result = env_rtf_dock(env)
        assert result == "docked", result
        figures["env_rtf_dock"].append(rtf)
        figures["cli_dataset_fps"].append(cli_dataset_fps(args.lagoon, args.frames, args.seed))
        figures["package_dataset_fps"].append(package_dataset_fps(args.frames, args.seed))
        print(f"run {run + 1}: " + ", ".join(f"{k} {v[-1]:.2f}" for k, v in figures.items()), flush=True)
    median = {k: statistics.median(v) for k, v in figures.items()}
    print(
        json.dumps(
            {
                **{k: [round(x, 3) for x in v] for k, v in figures.items()},
                "env_over_cli_rtf": round(median["env_rtf_dock"] / median["cli_rtf_dock"], 3),
                "dataset_over_cli_fps": round(median["package_dataset_fps"] / median["cli_dataset_fps"], 3),
            }
        )
    )


if __name__ == "__main__":
    main()
