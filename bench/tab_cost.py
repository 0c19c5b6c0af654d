"""CPU per lab tab, one source tree against another: `python -m bench.tab_cost [TREE ...]`.

Figure 6 in one number that a shared machine cannot fake: each TREE (a git worktree of some commit;
default this one) serves N tabs playing Ex. 5 on one worker, and the server's CPU seconds are read
from /proc over the window. Trees take turns, run after run, so a busy neighbour slows all of them
alike; medians are printed. A starved server sends fewer frames (Viser coalesces), so beside the
CPU per tab the cost of one frame is given, and what a tab costs at 30 frames/s.

    git worktree add /tmp/old f8d965a
    .venv/bin/python -m bench.tab_cost --tabs 50 --seconds 20 --repeat 3 /tmp/old .
"""

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

from app import ROOT
from bench.lab_scale import cpu_seconds, measure, wait_healthy
from bench.processes import stop
from bench.startup import _free_port


def start_in(tree: Path) -> tuple[subprocess.Popen, int]:
    """`python -m app serve` from `tree`'s own source, with this interpreter's packages."""
    port = _free_port()
    args = [sys.executable, "-m", "app", "serve", "--port", str(port)]
    if "max-connections-per-address" in (tree / "app" / "__main__.py").read_text():
        args += ["--max-connections-per-address", "0"]  # every tab comes from 127.0.0.1
    proc = subprocess.Popen(args, cwd=tree, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return wait_healthy(proc, port, f"the server of {tree}", attempts=1200)


def one_run(tree: Path, tabs: int, seconds: float, warmup: float) -> dict:
    """Idle CPU, then `tabs` tabs: CPU %, CPU per tab, per frame and fps of one run."""
    proc, port = start_in(tree)
    try:
        time.sleep(1.0)
        c0, t0 = cpu_seconds(proc.pid), time.monotonic()
        time.sleep(2.0)
        idle = 100 * (cpu_seconds(proc.pid) - c0) / (time.monotonic() - t0)
        r = measure(f"ws://127.0.0.1:{port}/lab/ex5", proc.pid, tabs, seconds, warmup)
    finally:
        stop(proc, grace=20)
    cpu, fps = r["server_cpu_percent"], r["fps_median"]
    return {
        "cpu": cpu,
        "per_tab": (cpu - idle) / tabs,
        "per_tab_at_30fps": 30 * (cpu - idle) / (tabs * fps) if fps else float("nan"),
        "fps": fps,
    }


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.tab_cost", description=__doc__.split("\n")[0])
    parser.add_argument("trees", nargs="*", type=Path, default=[ROOT])
    parser.add_argument("--tabs", type=int, default=50)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--warmup", type=float, default=6.0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    runs: dict[Path, list[dict]] = {tree: [] for tree in args.trees}
    for i in range(args.repeat):
        for tree in args.trees:
            r = one_run(tree.resolve(), args.tabs, args.seconds, args.warmup)
            runs[tree].append(r)
            print(f"run {i + 1} {tree}: " + ", ".join(f"{k} {v:.3g}" for k, v in r.items()), flush=True)
    print(f"medians of {args.repeat} runs, {args.tabs} tabs (CPU in % of one core):")
    for tree, rs in runs.items():
        med = {k: statistics.median(r[k] for r in rs) for k in rs[0]}
        print(
            f"  {tree}: {med['cpu']:.1f} %, {med['per_tab']:.2f} % per tab at {med['fps']:.1f} fps, "
            f"{med['per_tab_at_30fps']:.2f} % per tab at 30 fps"
        )


if __name__ == "__main__":
    main()
