"""`rplab export`: the command line's adapter over moodle.py and prairielearn.py."""

import argparse
import sys
from pathlib import Path

from app.variants import moodle, prairielearn
from app.variants.variant import TEMPLATES, parse_seeds


def run(args: argparse.Namespace) -> int:
    """Write the export; a clear message and exit status 2 on a bad template or seed list."""
    templates = args.template or list(TEMPLATES)
    unknown = [t for t in templates if t not in TEMPLATES]
    if unknown:
        print(
            f"rplab export: unknown template {unknown[0]!r}; templates: {', '.join(TEMPLATES)}",
            file=sys.stderr,
        )
        return 2
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError as exc:
        print(f"rplab export: {exc}", file=sys.stderr)
        return 2
    out = Path(args.output)
    if args.format == "moodle":
        qtypes = args.qtype or list(moodle.QTYPES)
        out.write_bytes(moodle.quiz(templates, seeds, qtypes))
        print(f"rplab export: {len(seeds)} variants of {', '.join(templates)} ({', '.join(qtypes)}) -> {out}")
        return 0
    folders = prairielearn.write(out, templates, seeds)
    print(
        f"rplab export: {len(folders)} PrairieLearn question folders ({len(seeds)} variants each template) -> {out}"
    )
    return 0
