"""The seed exam's routes answer what they answered when recorded (tests/exam/exam_requests.py).

Numbers are compared to 1e-9 relative: a user reads at most 6 significant digits, and moving a
computation to another code path (another lambdify, another summation order) changes the last bits.
Everything else (keys, strings, statuses, 422 texts) must be equal to the letter.
"""

import json
import math

import pytest

from tests.exam.exam_requests import RECORDED, REQUESTS, ask

ANSWERS = json.loads(RECORDED.read_text())


def same(now, then, where: str = "") -> list[str]:
    """The places where `now` differs from `then` (numbers to 1e-9 relative)."""
    if isinstance(then, bool) or isinstance(now, bool):
        return [] if now is then else [f"{where}: {now!r} != {then!r}"]
    if isinstance(then, int | float) and isinstance(now, int | float):
        ok = math.isclose(now, then, rel_tol=1e-9, abs_tol=1e-12)
        return [] if ok else [f"{where}: {now!r} != {then!r}"]
    if isinstance(then, dict) and isinstance(now, dict):
        if set(now) != set(then):
            return [f"{where}: keys {sorted(set(now) ^ set(then))} differ"]
        return [d for k in then for d in same(now[k], then[k], f"{where}.{k}")]
    if isinstance(then, list) and isinstance(now, list):
        if len(now) != len(then):
            return [f"{where}: length {len(now)} != {len(then)}"]
        return [
            d for i, (a, b) in enumerate(zip(now, then, strict=True)) for d in same(a, b, f"{where}[{i}]")
        ]
    return [] if now == then else [f"{where}: {str(now)[:80]!r} != {str(then)[:80]!r}"]


def test_every_request_is_recorded():
    assert [a["request"] for a in ANSWERS] == [list(r) for r in REQUESTS]


@pytest.mark.parametrize(
    ("method", "path", "body"), REQUESTS, ids=[f"{i}-{r[1]}" for i, r in enumerate(REQUESTS)]
)
def test_the_route_answers_as_recorded(client, method, path, body):
    then = next(a for a in ANSWERS if a["request"] == [method, path, body])
    now = ask(client, method, path, body)
    differences = same(now, {"status": then["status"], "body": then["body"]})
    assert not differences, "\n".join(differences[:10])


def test_the_comparison_sees_a_changed_number_and_a_changed_text():
    assert same({"a": [1.0, "x"]}, {"a": [1.0 + 1e-6, "x"]})
    assert same({"a": [1.0, "x"]}, {"a": [1.0, "y"]})
    assert not same({"a": [1.0, "x"]}, {"a": [1.0 + 1e-13, "x"]})
