#!/usr/bin/env python3
"""Grid search for the roulette (Algorithm 1) and bandit (UCB) selector parameters.

Runs `lagoon benchmark-planners` (lagoon protocol) on the four Venice scenarios with every
grid point written into a temporary copy of each scenario file, on tuning seeds that are
disjoint from the evaluation seeds 0..29, and prints each point's mean over the four
scenarios of the selector's mean total score (all seven methods scored), best first.

    python3 planner/scripts/tune_selectors.py --lagoon target/release/lagoon

The grids are the ones BENCHMARKS.md reports: roulette alpha in {0.05, 0.2, 0.5}, beta in
{0.05, 0.1, 0.3}, w_max in {3, 10} (w0 1, w_min 0.1); bandit c in {0.1, 0.5, sqrt 2}, discount
in {1, 0.98, 0.9}. The choice is by that mean score; it is left to the reader to keep or
change the scenario files (no file in the repository is rewritten).
"""

import argparse
import itertools
import json
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = [
    "venice-baseline",
    "venice-thruster-failure-third",
    "venice-thruster-failure-half",
    "venice-outlier",
]
EVALUATION_SEEDS = range(0, 30)

ROULETTE_GRID = [
    {"w0": 1.0, "w_min": 0.1, "w_max": w_max, "alpha": alpha, "beta": beta}
    for alpha, beta, w_max in itertools.product([0.05, 0.2, 0.5], [0.05, 0.1, 0.3], [3.0, 10.0])
]
BANDIT_GRID = [
    {"exploration": c, "discount": g}
    for c, g in itertools.product([0.1, 0.5, math.sqrt(2.0)], [1.0, 0.98, 0.9])
]


def ron_tuple(params):
    return "(" + ", ".join(f"{k}: {float(v)!r}" for k, v in params.items()) + ")"


def with_params(text, field, params):
    """The scenario text with the `field: (...)` line replaced by `params`."""
    pattern = re.compile(rf"^(\s*){field}: \([^)]*\),", re.MULTILINE)
    if not pattern.search(text):
        sys.exit(f"no `{field}: (...)` line to replace")
    return pattern.sub(lambda m: f"{m.group(1)}{field}: {ron_tuple(params)},", text, count=1)


def score(lagoon, field, params, method, seeds, first_seed, workdir):
    """Mean over the Venice scenarios of `method`'s mean total score with `params`."""
    totals = []
    for name in SCENARIOS:
        text = (ROOT / "assets" / "scenarios" / f"{name}.ron").read_text()
        path = Path(workdir) / f"{name}.ron"
        path.write_text(with_params(text, field, params))
        out = subprocess.run(
            [
                lagoon, "benchmark-planners", "--scenario", str(path),
                "--seeds", str(seeds), "--first-seed", str(first_seed),
                "--out", str(Path(workdir) / "out"), "--json",
            ],
            check=True, capture_output=True, text=True,
        ).stdout
        summary = json.loads(out.strip().splitlines()[-1])
        totals.append(summary["methods"][method]["total_score"])
    return sum(totals) / len(totals), totals


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lagoon", default=str(ROOT / "target" / "release" / "lagoon"))
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--selector", choices=["roulette", "ucb", "both"], default="both")
    args = ap.parse_args()
    tuning = range(args.first_seed, args.first_seed + args.seeds)
    if set(tuning) & set(EVALUATION_SEEDS):
        sys.exit(f"tuning seeds {tuning.start}..{tuning.stop - 1} overlap the evaluation seeds 0..29")
    grids = []
    if args.selector in ("roulette", "both"):
        grids.append(("roulette", "roulette", ROULETTE_GRID))
    if args.selector in ("ucb", "both"):
        grids.append(("bandit", "ucb", BANDIT_GRID))
    with tempfile.TemporaryDirectory() as workdir:
        for field, method, grid in grids:
            rows = []
            for params in grid:
                mean, totals = score(args.lagoon, field, params, method, args.seeds, args.first_seed, workdir)
                rows.append((mean, params, totals))
            rows.sort(key=lambda r: -r[0])
            print(f"{method}: seeds {tuning.start}..{tuning.stop - 1}, mean total score over {', '.join(SCENARIOS)}")
            for mean, params, totals in rows:
                per = ", ".join(f"{t:.1f}" for t in totals)
                print(f"  {mean:7.2f}  {ron_tuple(params)}  [{per}]")


if __name__ == "__main__":
    main()
