#!/usr/bin/env python3
"""Runs a long Lagoon job as shards on a Ray cluster, then merges them.

    python scripts/ray_sweep.py dataset|campaign|benchmark --shards N --out DIR \\
        [--address ADDR] [--gpus-per-shard G] -- <the lagoon command's own arguments>

Each shard is one Ray task (one CPU, or G GPUs with --gpus-per-shard) that runs
`lagoon dataset|dock-campaign|benchmark-planners ... --shard i/N --out SHARD_DIR/shard-i`;
a shard whose worker dies (killed, node lost) or whose `lagoon` is killed by a signal is
run again (up to --retries times; `dataset` and `dock-campaign` resume from what the
killed run wrote). When every shard is done, `lagoon merge KIND` joins the shard
directories into --out. The cluster is the one named by --address or RAY_ADDRESS; without
either a local one is started on 127.0.0.1 with --num-cpus CPUs. On a cluster of several
machines the shard directory must be on a file system every node sees (--shard-dir), and
`lagoon`, the scenario files and the working directory at the same paths on every node.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
COMMANDS = {
    "dataset": "dataset",
    "campaign": "dock-campaign",
    "benchmark": "benchmark-planners",
}
# Flags the driver sets itself on every shard.
OWN_FLAGS = ("--shard", "--out")
PR_SET_PDEATHSIG = 1


class ShardKilled(Exception):
    """`lagoon` ended by a signal: the shard is worth running again."""


def parse(argv: list[str]) -> argparse.Namespace:
    if "--" in argv:
        cut = argv.index("--")
        ours, lagoon_args = argv[:cut], argv[cut + 1 :]
    else:
        ours, lagoon_args = argv, []
    p = argparse.ArgumentParser(
        prog="ray_sweep.py",
        description=__doc__.split("\n\n")[0],
        epilog="Everything after `--` is passed to the lagoon command of each shard.",
    )
    p.add_argument("kind", choices=sorted(COMMANDS), help="the job to shard")
    p.add_argument("--shards", type=int, required=True, help="number of shards")
    p.add_argument("--out", type=Path, required=True, help="merged output directory")
    p.add_argument(
        "--address",
        help="Ray cluster address (default RAY_ADDRESS; without either, a local cluster)",
    )
    p.add_argument(
        "--shard-dir",
        type=Path,
        help="where the shards write (shared by every node; default OUT.shards)",
    )
    p.add_argument(
        "--gpus-per-shard",
        type=float,
        default=0.0,
        help="GPUs each shard asks for (a renderer on a GPU); default none, one CPU",
    )
    p.add_argument(
        "--retries", type=int, default=3, help="reruns of a shard whose worker or lagoon was killed"
    )
    p.add_argument(
        "--num-cpus",
        type=int,
        default=os.cpu_count() or 1,
        help="CPUs of the local cluster (ignored with an address)",
    )
    p.add_argument(
        "--lagoon",
        type=Path,
        help="the lagoon binary (default target/release/lagoon of this checkout, else PATH)",
    )
    args = p.parse_args(ours)
    args.lagoon_args = lagoon_args
    if args.shards < 1:
        p.error("--shards: expected at least 1")
    if args.retries < 0:
        p.error("--retries: expected 0 or more")
    if args.gpus_per_shard < 0:
        p.error("--gpus-per-shard: expected 0 or more")
    for arg in lagoon_args:
        if arg.split("=")[0] in OWN_FLAGS:
            p.error(f"`{arg}` after `--`: the driver sets --shard and --out of every shard")
    if args.lagoon is None:
        built = REPO / "target/release/lagoon"
        args.lagoon = built if built.exists() else Path("lagoon")
    if shutil.which(str(args.lagoon)) is None:
        p.error(f"--lagoon: {args.lagoon} is not an executable (build it: cargo build --release)")
    args.lagoon = Path(shutil.which(str(args.lagoon))).resolve()
    args.out = args.out.resolve()
    args.shard_dir = (args.shard_dir or args.out.with_name(args.out.name + ".shards")).resolve()
    return args


def die_with_parent() -> None:
    """In the child: SIGKILL when the worker that started it dies (Linux)."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except OSError:
        pass


def run_shard(command: list[str], cwd: str, log: str) -> dict:
    """The Ray task: one shard's lagoon run, its output appended to `log`."""
    started = time.time()
    with open(log, "a", encoding="utf-8") as out:
        out.write(f"# attempt at {started:.0f} in pid {os.getpid()}: {' '.join(command)}\n")
        out.flush()
        proc = subprocess.run(
            command, cwd=cwd, stdout=out, stderr=subprocess.STDOUT, preexec_fn=die_with_parent
        )
    if proc.returncode < 0:
        raise ShardKilled(f"lagoon ended by signal {-proc.returncode}")
    if proc.returncode != 0:
        tail = Path(log).read_text(encoding="utf-8", errors="replace").splitlines()[-5:]
        raise RuntimeError(f"lagoon exited {proc.returncode}: " + " | ".join(tail))
    return {"wall_s": time.time() - started, "pid": os.getpid()}


def attempts(log: Path) -> int:
    try:
        return sum(line.startswith("# attempt") for line in log.read_text().splitlines())
    except FileNotFoundError:
        return 0


def items_done(kind: str, shard_dirs: list[Path]) -> int | None:
    """Frames or trials the shards have written so far (None for benchmarks)."""
    if kind == "dataset":
        return sum(len(list((d / "records").glob("*.json"))) for d in shard_dirs)
    if kind == "campaign":
        total = 0
        for d in shard_dirs:
            try:
                total += (d / "trials.jsonl").read_text().count("\n")
            except FileNotFoundError:
                pass
        return total
    return None


def main(argv: list[str]) -> int:
    args = parse(argv)
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    import ray

    address = args.address or os.environ.get("RAY_ADDRESS")
    if address:
        ray.init(address=address, log_to_driver=False)
        where = f"cluster at {address}"
    else:
        ray.init(
            num_cpus=args.num_cpus,
            include_dashboard=False,
            log_to_driver=False,
            object_store_memory=100 * 1024 * 1024,
            _node_ip_address="127.0.0.1",
        )
        where = f"local cluster on 127.0.0.1, {args.num_cpus} CPUs"
    task = ray.remote(run_shard).options(
        num_cpus=1,
        num_gpus=args.gpus_per_shard,
        max_retries=args.retries,
        retry_exceptions=[ShardKilled],
    )
    logs = args.shard_dir / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    shard_dirs = [args.shard_dir / f"shard-{i}" for i in range(args.shards)]
    pending = {}
    started = time.time()
    for i, d in enumerate(shard_dirs):
        command = [str(args.lagoon), COMMANDS[args.kind], *args.lagoon_args]
        command += ["--shard", f"{i}/{args.shards}", "--out", str(d)]
        ref = task.remote(command, os.getcwd(), str(logs / f"shard-{i}.log"))
        pending[ref] = i
    print(f"ray_sweep: {args.shards} {args.kind} shards on the {where}; shards in {args.shard_dir}")
    failed = []
    last = None
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1, timeout=2.0)
        for ref in ready:
            i = pending.pop(ref)
            log = logs / f"shard-{i}.log"
            try:
                result = ray.get(ref)
                print(
                    f"ray_sweep: shard {i}/{args.shards} done in {result['wall_s']:.1f} s "
                    f"(attempts: {attempts(log)}), {args.shards - len(pending)}/{args.shards} shards",
                    flush=True,
                )
            except Exception as e:  # noqa: BLE001 - reported, the other shards go on
                failed.append(i)
                print(f"ray_sweep: shard {i}/{args.shards} failed: {e}; log {log}", flush=True)
        done = items_done(args.kind, shard_dirs)
        if done is not None and done != last:
            last = done
            print(f"ray_sweep: {done} {'frames' if args.kind == 'dataset' else 'trials'} written, "
                  f"{time.time() - started:.0f} s", flush=True)
    print(f"ray_sweep: shards finished {time.time() - started:.1f} s after submission", flush=True)
    ray.shutdown()
    if failed:
        print(f"ray_sweep: shards {failed} failed; rerun the same command to resume", file=sys.stderr)
        return 1
    merge = [str(args.lagoon), "merge", args.kind, *map(str, shard_dirs), "--out", str(args.out)]
    print("ray_sweep: " + " ".join(merge), flush=True)
    code = subprocess.run(merge).returncode
    if code == 0:
        print(f"ray_sweep: merged into {args.out} in {time.time() - started:.1f} s", flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
