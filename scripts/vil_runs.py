#!/usr/bin/env python3
"""Vehicle-in-the-loop reproduction (thesis §4.4, Tables 4.5 and 4.6): runs `lagoon mission`
for every (scenario, method, fidelity, seed), in parallel, and tabulates each configuration's
seed distribution beside the thesis' single run.

    python3 scripts/vil_runs.py --seeds 30 --jobs 2 --out out/vil

Every run's JSON report is appended to `<out>/runs.jsonl` as it ends (a rerun skips the runs
already there, so an interrupted campaign resumes); the table goes to `<out>/table.md`.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor, as_completed

# Thesis Table 4.5 (20 h, θ = 30): mean / max / min uptime per aMussel (%), aPad movement,
# mean number of active aMussels; Table 4.6 (pool, 7000 s): total score.
THESIS = {
    ("vil-pool", "cautious", 2400): (74.37, 87.38, 59.88, 307.2, 8.92),
    ("vil-pool", "greedy", 2400): (72.27, 87.16, 42.84, 247.8, 8.95),
    ("vil-bay", "greedy", 2400): (71.98, 90.31, 31.18, 186.4, 16.24),
    ("vil-pool", "none", 2400): (67.36, 79.56, 56.64, 0.0, 8.08),
}

# (scenario file, method, mission length s)
CONFIGS = [
    ("assets/scenarios/vil-pool.ron", "cautious", 2400),
    ("assets/scenarios/vil-pool.ron", "greedy", 2400),
    ("assets/scenarios/vil-bay.ron", "greedy", 2400),
    ("assets/scenarios/vil-pool.ron", "none", 2400),
    ("assets/scenarios/vil-pool.ron", "roulette", 7000),
    ("assets/scenarios/vil-pool.ron", "cautious", 7000),
]


def key(run):
    return (run["scenario"], run["method"], round(run["mission_s"]), run["fidelity"], run["seed"])


def run_one(binary, scenario, method, length, fidelity, seed, out):
    d = os.path.join(out, "runs", f"{os.path.basename(scenario)[:-4]}-{method}-{length}-{fidelity}-{seed}")
    cmd = [binary, "mission", "--scenario", scenario, "--method", method, "--mission-s", str(length),
           "--fidelity", fidelity, "--seed", str(seed), "--out", d, "--json"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {p.stderr.strip()}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def percentile_of(values, x):
    """Fraction of `values` at or below `x`, %."""
    return 100.0 * sum(v <= x for v in values) / len(values)


def table(runs, fidelities):
    lines = [
        "| scenario (length) | method | fidelity | seeds | uptime mean % (median [min, max]) | uptime max % | uptime min % | movement s | active | thesis (mean / max / min, movement, active) | thesis mean uptime at percentile |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for scenario, method, length in CONFIGS:
        name = os.path.basename(scenario)[:-4]
        for f in fidelities:
            rs = [r for r in runs if r["scenario"] == name and r["method"] == method
                  and round(r["mission_s"]) == length and r["fidelity"] == f]
            if not rs:
                continue
            col = lambda k: [r[k] for r in rs]
            m = col("uptime_mean_pct")
            fmt = lambda v: f"{statistics.mean(v):.2f} ({statistics.median(v):.2f} [{min(v):.2f}, {max(v):.2f}])"
            t = THESIS.get((name, method, length))
            thesis = f"{t[0]} / {t[1]} / {t[2]}, {t[3]}, {t[4]}" if t else "—"
            pct = f"{percentile_of(m, t[0]):.0f}" if t else "—"
            lines.append(
                f"| {name} ({length} s) | {method} | {f} | {len(rs)} | {fmt(m)} | {statistics.mean(col('uptime_max_pct')):.2f} | "
                f"{statistics.mean(col('uptime_min_pct')):.2f} | {statistics.mean(col('movement_s')):.0f} | "
                f"{statistics.mean(col('active_mean')):.2f} | {thesis} | {pct} |"
            )
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--fidelities", default="physics,des")
    ap.add_argument("--out", default="out/vil")
    ap.add_argument("--binary", default="target/release/lagoon")
    ap.add_argument("--only", default=None,
                    help="run only these configurations, e.g. vil-bay:greedy:2400,vil-pool:none:2400")
    a = ap.parse_args()
    if a.only:
        names = {f"{os.path.basename(s)[:-4]}:{m}:{n}": (s, m, n) for s, m, n in CONFIGS}
        unknown = [c for c in a.only.split(",") if c not in names]
        if unknown:
            ap.error(f"--only {','.join(unknown)}: not a configuration; expected one of {', '.join(names)}")
        CONFIGS[:] = [names[c] for c in a.only.split(",")]
    os.makedirs(a.out, exist_ok=True)
    journal = os.path.join(a.out, "runs.jsonl")
    runs = []
    if os.path.exists(journal):
        with open(journal) as f:
            for line in f:
                try:
                    runs.append(json.loads(line))
                except json.JSONDecodeError:
                    pass  # a torn last line from an interrupted campaign
    done = {key(r) for r in runs}
    fidelities = a.fidelities.split(",")
    todo = [
        (s, m, n, f, seed)
        for s, m, n in CONFIGS
        for f in fidelities
        for seed in range(a.seeds)
        if (os.path.basename(s)[:-4], m, n, f, seed) not in done
    ]
    with open(journal, "a") as log, ThreadPoolExecutor(a.jobs) as pool:
        futures = [pool.submit(run_one, a.binary, *t, a.out) for t in todo]
        for i, fut in enumerate(as_completed(futures), 1):
            r = fut.result()
            runs.append(r)
            log.write(json.dumps(r) + "\n")
            log.flush()
            os.fsync(log.fileno())
            print(f"{i}/{len(todo)} {r['scenario']} {r['method']} {r['fidelity']} seed {r['seed']}: "
                  f"uptime {r['uptime_mean_pct']:.2f} % in {r['wall_s']:.1f} s", file=sys.stderr)
    text = table(runs, fidelities)
    tmp = os.path.join(a.out, ".table.md.partial")
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, os.path.join(a.out, "table.md"))
    print(text)


if __name__ == "__main__":
    main()
