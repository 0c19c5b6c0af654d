"""`python -m bench [--quick] [--only MODULE ...]`: run every benchmark (or the named modules'
figures), print a table, write a JSON report."""

import argparse
import json
import os
import platform
import time
import traceback
from pathlib import Path

from bench import (
    api_load,
    checker,
    classroom,
    control,
    crowd,
    evaluation,
    lab_cost,
    lab_latency,
    lab_scale,
    redundancy,
    robots,
    simulation,
    startup,
    workers,
)
from bench.timing import failed

# The figures of README's table: 1-6, classroom mode, any robot (7), 1 vs 2 workers (8), the crowded room (9),
# typed value -> readout in Chromium (10), the answer checker.
FIGURES = [
    evaluation,
    lab_cost,
    simulation,
    api_load,
    startup,
    lab_scale,
    classroom,
    robots,
    workers,
    crowd,
    lab_latency,
    checker,
    redundancy,
    control,
]


def machine() -> dict:
    return {"cpus": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()}


# Keys every row has; any other number in a row (CPU, memory, bytes/s) is printed under it.
CORE = {"figure", "value", "unit", "target", "met", "baseline", "baseline_value", "ratio"}


def table(rows: list[dict]) -> str:
    lines = [f"{'figure':52} {'value':>12} {'baseline':>12} {'ratio':>8}  target (met?)"]
    for r in rows:
        base = f"{r['baseline_value']:.3f}" if "baseline_value" in r else ""
        ratio = f"{r['ratio']:.2f}x" if "ratio" in r else ""
        met = {True: "yes", False: "NO", None: "-"}[r["met"]]
        lines.append(
            f"{r['figure']:52} {r['value']:>10.3f} {r['unit']:<2}{base:>11} {ratio:>8}  {r['target']} ({met})"
        )
        details = {k: v for k, v in r.items() if k not in CORE and isinstance(v, int | float)}
        if details:
            lines.append(" " * 6 + ", ".join(f"{k} {v:.3g}" for k, v in details.items()))
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m bench")
    parser.add_argument("--quick", action="store_true", help="fewer repeats and smaller loads")
    parser.add_argument(
        "--json", type=Path, help="report path (bench/results/latest.json; with --only, only-MODULE....json)"
    )
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="MODULE",
        choices=[m.__name__.removeprefix("bench.") for m in FIGURES],
        help="run only these figures' modules (e.g. robots for figure 7)",
    )
    args = parser.parse_args()
    modules = [m for m in FIGURES if args.only is None or m.__name__.removeprefix("bench.") in args.only]
    # a partial run leaves the whole run's report alone: the next whole run compares itself with that one
    args.json = args.json or Path(
        "bench/results", "only-" + "-".join(args.only) + ".json" if args.only else "latest.json"
    )
    rows: list[dict] = []
    args.json.parent.mkdir(parents=True, exist_ok=True)
    # After every module into a partial report, so a later figure that hangs or is interrupted loses
    # nothing measured so far; the report itself is replaced at the end only, as figures compare
    # themselves with the previous run's (bench.startup reads it while this run goes on).
    partial = args.json.with_name(args.json.stem + ".partial.json")
    for module in modules:
        rows.extend(figures_of(module, args.quick))
        report = {
            "when": time.strftime("%Y-%m-%d %H:%M:%S"),
            "quick": args.quick,
            "machine": machine(),
            "figures": rows,
        }
        partial.write_text(json.dumps(report, indent=2))
    partial.replace(args.json)
    print(table(rows))
    print(f"\nreport written to {args.json}")


def figures_of(module, quick: bool) -> list[dict]:
    """One module's rows; if it fails, one row saying so (and the run goes on to the next module)."""
    name = module.__name__.removeprefix("bench.")
    try:
        rows = module.run(quick=quick)
    except Exception as error:  # noqa: BLE001 - any failure of one figure is reported, not fatal
        traceback.print_exc()
        rows = [failed(name, error)]
    print(table(rows), flush=True)
    return rows


if __name__ == "__main__":
    main()
