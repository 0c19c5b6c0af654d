"""The archived exams' elastic exercises solved by the engine, against their printed solutions.

June 12, 2024, Ex. 3 (motor-side PD, no gravity): the printed proof finds (theta_d, theta_d, 0, 0) the
only equilibrium with V' = -dtheta^T K_D dtheta. July 8, 2024, Ex. 3 (two masses, a pulley and a damped
spring): the printed model (7)-(8), tau_d = -M g0, theta_d = q_d - K^-1 M g0, the Hessian [[K + K_P, -K],
[-K, K]], the open loop's denominator s den3(s) and the inverse dynamics tau_d(t), transcribed here.
"""

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from app.exams import format, solve, types
from app.robots.control import transmission as tr

CONTENT = Path(__file__).resolve().parents[2] / "content" / "exams"


def _exercise(exam: str, ident: str):
    return next(e for e in format.read(CONTENT / exam).exercises if e.id == ident)


def _row(solution, start: str):
    return next(r for r in solution.rows if r.label.startswith(start))


def test_june_2024_ex3_theta_d_is_the_only_equilibrium_and_attracts():
    ex = _exercise("2024-06-12", "3")
    assert ex.type == "elastic-joints-pd" and ex.solvable
    p = ex.parameters
    assert isinstance(p, types.ElasticJointsPD) and not p.gravity
    out = solve.job(ex.type, p, ex.robot)
    theta_d = np.array(p.q_d)
    assert np.allclose(_row(out, "θ_d").values, theta_d)
    # the multi-start search finds one rest state: theta_d
    assert [r.label for r in out.rows if r.label.startswith("rest state")] == ["rest state 1 of 1 found: q"]
    assert np.allclose(_row(out, "rest state 1").values, theta_d, atol=1e-9)
    assert np.abs(_row(out, "q̇(T)").values).max() < 1e-3 and np.abs(_row(out, "θ̇(T)").values).max() < 1e-3
    assert np.abs(_row(out, "q(T)").values).max() < 1e-4
    assert np.abs(_row(out, "θ(T)").values).max() < 1e-4
    assert _row(out, "largest increase of V").values[0] <= 1e-9
    assert "V̇ = −θ̇ᵀ Kd θ̇" in " ".join(out.notes)


def _printed_system():
    B, M, K, D, Ft, Fq, g0 = sp.symbols("B M K D F_theta F_q g0", positive=True)
    t = sp.Symbol("t")
    th, q = sp.Function("theta")(t), sp.Function("q")(t)
    motor = B * th.diff(t, 2) + K * (th - q) + D * (th.diff(t) - q.diff(t)) + Ft * th.diff(t)  # (7), = tau
    load = M * q.diff(t, 2) + K * (q - th) - M * g0 + D * (q.diff(t) - th.diff(t)) + Fq * q.diff(t)  # (8)
    return (B, M, K, D, Ft, Fq, g0), motor, load


def test_july_2024_ex3_the_derived_model_is_the_printed_one():
    _, printed_motor, printed_load = _printed_system()
    motor, load = tr.model()
    assert sp.expand(motor - printed_motor) == 0 and sp.expand(load - printed_load) == 0


def test_july_2024_ex3_the_numbers_are_the_printed_formulas():
    ex = _exercise("2024-07-08", "3")
    assert ex.type == "elastic-transmission" and ex.solvable
    p = ex.parameters
    assert isinstance(p, types.ElasticTransmission)
    out = solve.job(ex.type, p, ex.robot)
    B, M, K, Ft, Fq, g0, Kp = p.B, p.M, p.K, p.F_theta, p.F_q, p.g0, p.Kp
    # (11): tau_d = -M g0, theta_d = q_d - K^-1 M g0
    assert _row(out, "τ_d = −M g0").values == pytest.approx((-M * g0, p.q_d - M * g0 / K))
    # the Hessian of P is [[K + K_P, -K], [-K, K]]
    H = np.array([[K + Kp, -K], [-K, K]])
    assert _row(out, "eigenvalues of the potential").values == pytest.approx(tuple(np.linalg.eigvalsh(H)))
    assert _row(out, "largest real part").values[0] < 0
    assert _row(out, "θ(T), q(T)").values == pytest.approx((p.q_d - M * g0 / K, p.q_d), abs=1e-5)
    assert _row(out, "largest increase of V").values[0] <= 1e-9
    # the printed tau_d(t): B M K^-1 q'''' + (F_theta M + F_q B) K^-1 q''' + ((B + M) + F_theta F_q K^-1) q''
    # + (F_theta + F_q) q' - M g0
    printed = (Ft + Fq, B + M + Ft * Fq / K, (Ft * M + Fq * B) / K, B * M / K)
    assert _row(out, "τ_d(t) (D = 0)").values == pytest.approx(printed, rel=1e-12)


def test_july_2024_ex3_the_open_loop_has_the_printed_denominator():
    system = tr.Transmission(1.0, 2.0, 100.0, 0.5, 2.0, 1.0, 9.81)
    B, M, K, D, Ft, Fq = 1.0, 2.0, 100.0, 0.5, 2.0, 1.0
    A, _ = tr.closed_loop(system, lambda _th, _q: 0)
    den3 = [B * M, (D + Ft) * M + (D + Fq) * B, (B + M) * K + (Ft + Fq) * D + Ft * Fq, (Ft + Fq) * K]
    printed = np.sort_complex(np.concatenate([np.roots(den3), [0.0]]))
    assert np.allclose(np.sort_complex(np.linalg.eigvals(A)), printed, atol=1e-9)


def test_july_2024_ex3_feedback_on_the_load_is_stable_only_for_small_gains():
    system = tr.Transmission(1.0, 2.0, 100.0, 0.5, 2.0, 1.0, 9.81)
    limit = tr.load_feedback_limit(system)
    assert 0 < limit < np.inf
    # on either side of the limit, the poles of tau = -M g0 + Kp (q_d - q) from the model
    for kp, stable in ((0.9 * limit, True), (1.1 * limit, False)):
        A, _ = tr.closed_loop(system, lambda _th, q, kp=kp: -kp * q)
        assert (np.linalg.eigvals(A).real.max() < 0) == stable
