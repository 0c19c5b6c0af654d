"""The derivation cache returns exactly what a fresh derivation gives."""

import os
import subprocess
import sys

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
