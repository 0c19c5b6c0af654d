"""The seed exam's routes answer what they answered when recorded (tests/exam/record_responses.py).

Statuses, keys, strings, ints, booleans and 422 texts must be equal to the letter; a float must be
within 1e-12 relative (+ 1e-15 absolute, for results that are zero up to rounding) of the recorded
one: moving a computation to another code path (another compiled function, another summation order)
may change its last bits, about 1e-16 relative per operation, and nothing a user reads.

Except where the integrator itself changed: Ex. 4 with a wrong model in the controller was recorded
from scipy's odeint and is now integrated by the engine's one integrator (solve_ivp's LSODA, both at
rtol 1e-8, atol 1e-10). Two adaptive integrators agree to their error control, not to rounding, so
those entries (INTEGRATED) are compared at a tolerance each, set just above the difference measured.
"""

import json
import math

from tests.exam.record_responses import HEAVY, RECORDED, REQUESTS, SIMULATION, ask

ANSWERS = json.loads(RECORDED.read_text())["answers"]
RELATIVE, ABSOLUTE = 1e-12, 1e-15

# (relative, absolute) per integrated request's body: the integrators' rtol, and an absolute tolerance
# just above the largest difference measured (in tau, where the joint torques reach 1.3e3 N m)
HEAVY_BELIEF = {"robot": HEAVY, **SIMULATION, "belief": {**HEAVY, "m2": 3.0, "I1": 0.2}, "duration": 0.3}
INTEGRATED = {
    # measured: |diff| <= 3.0e-7 (tau), 1.6e-8 (dq), 4.9e-10 (q), 2.1e-10 (x)
    json.dumps({**SIMULATION, "belief": {"m2": 4.5}}): (1e-8, 5e-7),
    # measured: |diff| <= 1.9e-8 (tau), 3.9e-10 (dq), 1.5e-11 (q), 6.0e-12 (x)
    json.dumps(HEAVY_BELIEF): (1e-8, 3e-8),
}


def same(now, then, where: str = "", tolerance: tuple[float, float] = (RELATIVE, ABSOLUTE)) -> list[str]:
    """The places where `now` differs from `then` (floats to the relative + absolute tolerance, the
    rest exactly)."""
    if type(now) is not type(then):
        return [f"{where}: {now!r} ({type(now).__name__}) != {then!r} ({type(then).__name__})"]
    if isinstance(then, float):
        ok = math.isclose(now, then, rel_tol=tolerance[0], abs_tol=tolerance[1])
        return [] if ok else [f"{where}: {now!r} != {then!r}"]
    if isinstance(then, dict):
        if set(now) != set(then):
            return [f"{where}: keys {sorted(set(now) ^ set(then))} differ"]
        return [d for k in then for d in same(now[k], then[k], f"{where}.{k}", tolerance)]
    if isinstance(then, list):
        if len(now) != len(then):
            return [f"{where}: length {len(now)} != {len(then)}"]
        return [
            d
            for i, (a, b) in enumerate(zip(now, then, strict=True))
            for d in same(a, b, f"{where}[{i}]", tolerance)
        ]
    return [] if now == then else [f"{where}: {str(now)[:80]!r} != {str(then)[:80]!r}"]


def test_every_request_is_recorded():
    assert [a["request"] for a in ANSWERS] == [list(r) for r in REQUESTS]


def test_the_routes_answer_as_recorded(client):
    differences = []
    for (method, path, body), then in zip(REQUESTS, ANSWERS, strict=True):
        now = ask(client, method, path, body)
        tolerance = INTEGRATED.get(json.dumps(body), (RELATIVE, ABSOLUTE))
        found = same(now, {"status": then["status"], "body": then["body"]}, tolerance=tolerance)
        differences += [f"{method} {path} {json.dumps(body)[:60]}{d}" for d in found[:3]]
    assert not differences, "\n".join(differences[:20])


def test_the_comparison_sees_a_changed_number_a_changed_text_and_a_changed_type():
    assert same({"a": [1.0, "x"]}, {"a": [1.0 + 1e-11, "x"]})
    assert same({"a": [1.0, "x"]}, {"a": [1.0, "y"]})
    assert same({"a": [1]}, {"a": [1.0]})
    assert same({"a": [0.0]}, {"a": [1e-14]})
    assert not same({"a": [1.0, "x"]}, {"a": [1.0 + 1e-13, "x"]})
    assert not same({"a": [0.0]}, {"a": [1e-16]})


def test_every_integrated_entry_is_a_recorded_request():
    assert set(INTEGRATED) <= {json.dumps(body) for _, _, body in REQUESTS}
