"""The derivation cache returns exactly what a fresh derivation gives."""

import os
import random
import subprocess
import sys
import time

import pytest

from app import ROOT, cache

DUMP = """
from app.model import derivation
from app.exercises import ex2, ex3, ex4, ex5
from app.steps import text
for k, st in derivation().steps.items():
    print(k, text(st.expr))
for m in (ex2, ex3, ex4, ex5):
    for k, st in m.derivation().items():
        print(m.__name__, k, text(st.expr))
"""


def dump(env_extra: dict[str, str]) -> str:
    env = {**os.environ, **env_extra}
    return subprocess.run(
        [sys.executable, "-c", DUMP], cwd=ROOT, env=env, capture_output=True, text=True, check=True
    ).stdout


def test_cached_derivation_equals_a_fresh_one(tmp_path):
    fresh = dump({"RPLAB_NO_CACHE": "1"})
    env = {"XDG_CACHE_HOME": str(tmp_path)}
    first = dump(env)  # derives and stores
    assert list((tmp_path / "rplab").glob("model-*.pickle"))
    second = dump(env)  # loads
    assert fresh == first == second
    assert fresh.count("\n") > 30


def test_fingerprint_covers_the_model_source():
    assert any(p == "app/model.py" for p in cache._SOURCES)
    assert len(cache.fingerprint()) == 16


RACE = """
import pickle, sys, zlib
from pathlib import Path
from app import cache
path = Path(sys.argv[1]) / "race.pickle"
values = [list(range(n, n + 200_000)) for n in (0, 7)]  # ~1 MB pickles: writes take a while
torn = 0
for i in range(30):
    if sys.argv[2] == "write":
        cache._store(path, values[i % 2])
    else:
        try:
            with open(path, "rb") as f:
                value = pickle.loads(zlib.decompress(f.read()))
        except FileNotFoundError:
            continue
        torn += value not in values
print(torn)
"""


def test_concurrent_workers_never_read_a_half_written_cache_file(tmp_path):
    """`--workers N` shares one cache folder: writes are atomic (write aside, then rename)."""
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", RACE, str(tmp_path), role], cwd=ROOT, stdout=subprocess.PIPE, text=True
        )
        for role in ("write", "write", "read", "read", "read")
    ]
    outputs = [p.communicate(timeout=120)[0].strip() for p in procs]
    assert all(p.returncode == 0 for p in procs), outputs
    assert outputs[2:] == ["0", "0", "0"]  # every read saw a whole value
    assert [p.name for p in tmp_path.iterdir()] == ["race.pickle"]  # no temporary file left behind


def test_the_folder_is_capped_and_the_least_recently_used_results_go_first(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setenv(cache.MAX_MB_ENV, "0.05")  # 50 kB: five results of 9 kB
    monkeypatch.delenv("RPLAB_NO_CACHE", raising=False)
    folder = cache.cache_dir()
    payload = random.Random(0).randbytes(9_000)  # incompressible: 9 kB on disk too
    for i in range(5):
        cache.cached(f"r{i}", lambda: payload)
    files = {i: folder / f"r{i}-{cache.fingerprint()}.pickle" for i in range(5)}
    for i, path in files.items():  # used an hour ago, r0 first
        os.utime(path, (0, time.time() - 3600 + i))
    used_before = files[0].stat().st_mtime
    assert cache.cached("r0", lambda: b"derived again") == payload  # loaded: now the most recent
    assert files[0].stat().st_mtime > used_before
    cache.cached("r5", lambda: payload)  # 54 kB now: the least recently used one goes
    left = sorted(p.name.partition("-")[0] for p in folder.glob("*.pickle"))
    assert left == ["r0", "r2", "r3", "r4", "r5"]
    assert sum(p.stat().st_size for p in folder.glob("*.pickle")) <= 50_000
    # A result larger than the whole cap is still kept (the one just derived), the rest make room.
    cache.cached("big", lambda: random.Random(1).randbytes(80_000))
    assert [p.name.partition("-")[0] for p in folder.glob("*.pickle")] == ["big"]


def test_the_cap_comes_from_the_environment_or_the_default(monkeypatch):
    monkeypatch.delenv(cache.MAX_MB_ENV, raising=False)
    assert cache.max_bytes() == cache.DEFAULT_MAX_MB * 1_000_000
    monkeypatch.setenv(cache.MAX_MB_ENV, "2.5")
    assert cache.max_bytes() == 2_500_000


def test_serve_takes_the_cap_as_an_option():
    from app.__main__ import parse_args

    assert parse_args(["serve", "--cache-max-mb", "2.5"]).cache_max_mb == 2.5
    assert parse_args(["serve"]).cache_max_mb is None  # then the environment or the default
    with pytest.raises(SystemExit):
        parse_args(["serve", "--cache-max-mb", "0"])
