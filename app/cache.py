"""A disk cache for the symbolic derivations, keyed by the source that produces them.

Deriving takes about 1.5 s; loading the pickled result takes a few milliseconds.
The key hashes every module that shapes an expression and sympy's version, so a
change to any of them derives afresh. Set RPLAB_NO_CACHE=1 to bypass it.

Every robot a visitor describes adds a file, so the folder is capped: after a store that may take it
past the cap, the least recently used files (by modification time, which a load renews) are removed
until the folder holds at most RPLAB_CACHE_MAX_MB megabytes (default DEFAULT_MAX_MB; `rplab serve
--cache-max-mb`). "May" by this process's count, the folder's size when it last looked (at most
RESCAN_SECONDS ago) plus what it stored since: looking means a stat of every file (about 90 ms for
12 000 of them on a loaded machine), once per new robot before; other processes' stores since are
seen at the next look.
"""

import contextlib
import functools
import hashlib
import os
import pickle
import tempfile
import time
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import sympy as sp

from app import ROOT

T = TypeVar("T")

MAX_MB_ENV = "RPLAB_CACHE_MAX_MB"
DEFAULT_MAX_MB = 100  # thousands of described robots (one takes 5 to 15 kB, compressed)

# Names of the derivations this process loaded from disk instead of deriving.
loaded: set[str] = set()
RESCAN_SECONDS = 10.0
_sizes: dict[Path, tuple[int, float]] = {}  # folder -> (its bytes by this process's count, when looked at)

_SOURCES = ("app/steps.py", "app/model.py", "app/cache.py", "app/exercises", "app/robots")


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "rplab"


@functools.cache
def fingerprint() -> str:
    """Hash of the deriving source files and sympy's version."""
    return files_fingerprint([ROOT / name for name in _SOURCES], "*.py", sp.__version__)


def files_fingerprint(paths: list[Path], pattern: str = "*", *versions: str) -> str:
    """Hash of the files (folders walked for `pattern`), their names and the given versions."""
    digest = hashlib.sha256("\0".join(versions).encode())
    for path in paths:
        top = path.parent  # names from there: a copy of a folder elsewhere hashes as the folder does
        for file in sorted(path.rglob(pattern)) if path.is_dir() else [path]:
            if file.is_file() and "__pycache__" not in file.parts:
                digest.update(file.relative_to(top).as_posix().encode())
                digest.update(file.read_bytes())
    return digest.hexdigest()[:16]


def max_bytes() -> int:
    """The folder's size cap in bytes, from RPLAB_CACHE_MAX_MB (megabytes, 10^6 bytes)."""
    try:
        megabytes = float(os.environ.get(MAX_MB_ENV) or DEFAULT_MAX_MB)
    except ValueError:
        megabytes = DEFAULT_MAX_MB
    return int(max(megabytes, 0.0) * 1_000_000)


def enabled() -> bool:
    return os.environ.get("RPLAB_NO_CACHE", "") not in ("1", "true", "yes")


def stored(name: str) -> bool:
    """Whether a result of `name` for the current source is on disk."""
    return (cache_dir() / f"{name}-{fingerprint()}.pickle").exists()


def cached(name: str, derive: Callable[[], T]) -> T:
    """Load the pickled result of `name` if the deriving source is unchanged, else derive and store it."""
    if not enabled():
        return derive()
    path = cache_dir() / f"{name}-{fingerprint()}.pickle"
    try:
        with open(path, "rb") as f:
            result = pickle.loads(zlib.decompress(f.read()))
        _touch(path)
        loaded.add(name)
        return result
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError, zlib.error):
        pass
    result = derive()
    _store(path, result)
    return result


def disk_cached(name: str) -> Callable:
    """Decorate a derivation of no arguments with `cached`."""

    def decorate(derive: Callable) -> Callable:
        @functools.wraps(derive)
        def wrapper():
            return cached(name, derive)

        return wrapper

    return decorate


def _store(path: Path, result: object) -> None:
    # Written atomically so that parallel processes never read half a file; failures only cost speed.
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, delete=False) as f:
            # compressed: a model keeps its steps as ring elements' terms, repetitive and 5-15x smaller so
            data = zlib.compress(pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL), 6)
            f.write(data)
        os.replace(f.name, path)
    except OSError:
        return
    limit, known = max_bytes(), _sizes.get(path.parent)
    if known is not None and known[0] + len(data) <= limit and time.monotonic() - known[1] < RESCAN_SECONDS:
        _sizes[path.parent] = (known[0] + len(data), known[1])
        return
    _sizes[path.parent] = (evict(path.parent, limit, keep=path), time.monotonic())


def _touch(path: Path) -> None:
    # The modification time is the "last used" time of the eviction order (atime is often not kept).
    with contextlib.suppress(OSError):
        os.utime(path)


def evict(folder: Path, limit: int, keep: Path | None = None) -> int:
    """Remove the least recently used results until `folder` holds at most `limit` bytes of them; the
    bytes left."""
    entries = []
    try:
        with os.scandir(folder) as it:
            for entry in it:
                if entry.name.endswith(".pickle"):
                    try:
                        info = entry.stat()
                    except OSError:
                        continue  # removed meanwhile by another process
                    entries.append((info.st_mtime, info.st_size, entry.path))
    except OSError:
        return 0
    total = sum(size for _, size, _ in entries)
    for _, size, name in sorted(entries):
        if total <= limit:
            break
        if keep is not None and name == str(keep):
            continue
        with contextlib.suppress(OSError):  # another process removed it first
            os.remove(name)
        total -= size
    return total
