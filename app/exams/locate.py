"""Where a field of an exam's TOML or JSON file is written: the line a lecturer's editor jumps to."""

import re

_HEADER = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\-\"]+)\s*\]\]?")
_KEY = re.compile(r"^\s*([A-Za-z0-9_\-]+|\"[^\"]+\")\s*=")


def toml_line(text: str, loc: tuple) -> int:
    """The 1-based line of the key at `loc` (("exercise", 1, "parameters", "q") ...): the deepest part of
    the path found in its block, else the block's header, else line 1."""
    lines = text.splitlines()
    block: tuple = ()  # the table the line is in, with array-of-tables indices
    counts: dict[str, int] = {}
    best = 1
    best_depth = -1
    wanted = tuple(str(part) for part in loc)
    for number, line in enumerate(lines, start=1):
        header = _HEADER.match(line)
        if header:
            name = header.group(2).replace('"', "")
            parts = tuple(name.split("."))
            if header.group(1) == "[[":
                counts[name] = counts.get(name, -1) + 1
                block = (*parts[:-1], parts[-1], str(counts[name]))
            else:
                head = parts[0]
                block = (head, str(counts[head]), *parts[1:]) if head in counts else parts
            depth = _matched(block, wanted)
            if depth > best_depth and depth == len(block):
                best, best_depth = number, depth
            continue
        key = _KEY.match(line)
        if key:
            path = (*block, key.group(1).strip('"'))
            depth = _matched(path, wanted)
            if depth == len(path) and depth > best_depth:
                best, best_depth = number, depth
    return best


def _matched(path: tuple, wanted: tuple) -> int:
    """How many leading parts of `path` equal those of `wanted`."""
    n = 0
    for a, b in zip(path, wanted, strict=False):
        if a != b:
            break
        n += 1
    return n


def json_line(text: str, field: str) -> int:
    """The line where a JSON file names the last key of a description's field ("links[1].mass" -> mass)."""
    names = [p for p in re.split(r"[.\[\]]", field) if p and not p.isdigit()]
    if not names:
        return 1
    for number, line in enumerate(text.splitlines(), start=1):
        if f'"{names[-1]}"' in line:
            return number
    return 1
