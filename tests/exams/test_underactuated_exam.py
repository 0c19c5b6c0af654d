"""July 8, 2024, Ex. 4 (the Pendubot) solved by the engine, against its printed solution: the forced
equilibria q2 = -q1 ± pi/2 held by tau_bar = g0 (m1 dc1 + m2 l1) cos q1 (22), and the linear model (23)
with G = -[[a4 s1 + a5 s12, a5 s12], [a5 s12, a5 s12]], a4 = g0 (m1 dc1 + m2 l1), a5 = g0 m2 dc2,
transcribed here."""

from pathlib import Path

import numpy as np

from app import robots
from app.exams import format, solve, types
from app.robots.control import underactuated as ua
from app.robots.control.plant import plant

CONTENT = Path(__file__).resolve().parents[2] / "content" / "exams"


def _row(solution, start: str):
    return next(r for r in solution.rows if r.label.startswith(start))


def test_july_2024_ex4_the_equilibrium_torque_and_linear_model_are_the_printed_ones():
    ex = next(e for e in format.read(CONTENT / "2024-07-08").exercises if e.id == "4")
    assert ex.type == "underactuated-equilibria" and ex.solvable
    assert isinstance(ex.parameters, types.UnderactuatedEquilibria)
    out = solve.job(ex.type, ex.parameters, ex.robot)
    v = robots.robot("2R").values
    q1, q2 = _row(out, "forced equilibrium").values
    assert np.isclose(np.cos(q1 + q2), 0.0, atol=1e-12)
    a4, a5 = v["g0"] * (v["m1"] * v["dc1"] + v["m2"] * v["l1"]), v["g0"] * v["m2"] * v["dc2"]
    assert np.isclose(_row(out, "τ̄").values[0], a4 * np.cos(q1))
    d = robots.robot("2R")
    lin = ua.linearize(d, plant(d), [2], np.array([q1, q2]))
    s1, s12 = np.sin(q1), np.sin(q1 + q2)
    assert np.allclose(lin.G, -np.array([[a4 * s1 + a5 * s12, a5 * s12], [a5 * s12, a5 * s12]]))
    assert all(p < 0 for p in _row(out, "closed-loop poles").values)
    assert max(abs(e) for e in _row(out, "q(T) − q̄").values) < 1e-2 * 0.05
    assert any("q2 = -q1 + pi/2" in n and "q2 = -q1 - pi/2" in n for n in out.notes)
    assert any("4 of 4 (controllable)" in n for n in out.notes)
