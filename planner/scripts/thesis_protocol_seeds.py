#!/usr/bin/env python3
"""How often roulette comes first under the thesis protocol, over many start states.

The thesis protocol (`lagoon benchmark-planners --protocol thesis`) uses one start state;
this runs it from each of `--seeds` start states (seeds 0..) for every scenario given and
prints, per scenario, how often roulette's total score (of per-cycle means) ranks 1, 2, ...
among the thesis' methods. `--runs 1` removes the best-of-five advantage of the selectors.

    python3 planner/scripts/thesis_protocol_seeds.py --lagoon target/release/lagoon --runs 5
"""

import argparse
import json
import subprocess
import tempfile
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_SCENARIOS = [
    "venice-baseline",
    "venice-thruster-failure-third",
    "venice-thruster-failure-half",
    "venice-outlier",
    "biograd-pool",
    "biograd-bay",
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lagoon", default=str(ROOT / "target" / "release" / "lagoon"))
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("scenarios", nargs="*", default=DEFAULT_SCENARIOS)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as out:
        for name in args.scenarios:
            ranks = []
            for seed in range(args.seeds):
                line = subprocess.run(
                    [
                        args.lagoon, "benchmark-planners",
                        "--scenario", str(ROOT / "assets" / "scenarios" / f"{name}.ron"),
                        "--protocol", "thesis", "--runs", str(args.runs),
                        "--first-seed", str(seed), "--out", out, "--json",
                    ],
                    check=True, capture_output=True, text=True,
                ).stdout.strip().splitlines()[-1]
                scores = {m["method"]: m["table"]["total_score"] for m in json.loads(line)["methods"]}
                ranks.append(1 + sum(v > scores["roulette"] for v in scores.values()))
            counts = dict(sorted(Counter(ranks).items()))
            print(f"{name}: best of {args.runs}, seeds 0..{args.seeds - 1}: roulette first on "
                  f"{counts.get(1, 0)} of {args.seeds}; ranks {counts}")


if __name__ == "__main__":
    main()
