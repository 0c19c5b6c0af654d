"""The seed exam's routes answer what they answered when recorded (tests/exam/record_responses.py).

Statuses, keys, strings, ints, booleans and 422 texts must be equal to the letter; a float must be
within 1e-12 relative (+ 1e-15 absolute, for results that are zero up to rounding) of the recorded
one: moving a computation to another code path (another compiled function, another summation order)
may change its last bits, about 1e-16 relative per operation, and nothing a user reads.
"""

import json
import math

from tests.exam.record_responses import RECORDED, REQUESTS, ask

ANSWERS = json.loads(RECORDED.read_text())["answers"]
RELATIVE, ABSOLUTE = 1e-12, 1e-15


def same(now, then, where: str = "") -> list[str]:
    """The places where `now` differs from `then` (floats to RELATIVE + ABSOLUTE, the rest exactly)."""
    if type(now) is not type(then):
        return [f"{where}: {now!r} ({type(now).__name__}) != {then!r} ({type(then).__name__})"]
    if isinstance(then, float):
        ok = math.isclose(now, then, rel_tol=RELATIVE, abs_tol=ABSOLUTE)
        return [] if ok else [f"{where}: {now!r} != {then!r}"]
    if isinstance(then, dict):
        if set(now) != set(then):
            return [f"{where}: keys {sorted(set(now) ^ set(then))} differ"]
        return [d for k in then for d in same(now[k], then[k], f"{where}.{k}")]
    if isinstance(then, list):
        if len(now) != len(then):
            return [f"{where}: length {len(now)} != {len(then)}"]
        return [
            d for i, (a, b) in enumerate(zip(now, then, strict=True)) for d in same(a, b, f"{where}[{i}]")
        ]
    return [] if now == then else [f"{where}: {str(now)[:80]!r} != {str(then)[:80]!r}"]


def test_every_request_is_recorded():
    assert [a["request"] for a in ANSWERS] == [list(r) for r in REQUESTS]


def test_the_routes_answer_as_recorded(client):
    differences = []
    for (method, path, body), then in zip(REQUESTS, ANSWERS, strict=True):
        now = ask(client, method, path, body)
        found = same(now, {"status": then["status"], "body": then["body"]})
        differences += [f"{method} {path} {json.dumps(body)[:60]}{d}" for d in found[:3]]
    assert not differences, "\n".join(differences[:20])


def test_the_comparison_sees_a_changed_number_a_changed_text_and_a_changed_type():
    assert same({"a": [1.0, "x"]}, {"a": [1.0 + 1e-11, "x"]})
    assert same({"a": [1.0, "x"]}, {"a": [1.0, "y"]})
    assert same({"a": [1]}, {"a": [1.0]})
    assert same({"a": [0.0]}, {"a": [1e-14]})
    assert not same({"a": [1.0, "x"]}, {"a": [1.0 + 1e-13, "x"]})
    assert not same({"a": [0.0]}, {"a": [1e-16]})
