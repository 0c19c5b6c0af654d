"""Exam variants: reproducible seeds, valid data for 1 000 seeds, answers cross-checked."""

import numpy as np
import pytest
import sympy as sp

from app.robots.exercises.optimal_velocity import optimal_velocity_pseudoinverse
from app.variants import TEMPLATES, draw, is_feasible, variant
from app.variants import families as fam

SEEDS = range(1000)


@pytest.mark.parametrize("template", TEMPLATES)
def test_same_seed_same_variant(template):
    a, b = variant(template, 7), variant(template, 7)
    assert a.statement == b.statement and a.note == b.note
    assert [q.expr for q in a.questions] == [q.expr for q in b.questions]
    assert variant(template, 8).note != a.note


def test_the_draw_is_pinned_across_machines():
    # default_rng([crc32(template), seed]) is specified by numpy (PCG64, SeedSequence): these values
    # are what any machine draws; a change of stream or of the sampling order breaks this test.
    preset, numbers = draw("ex1", 1)
    assert preset == "rp-2024-09-19"
    assert {s.name: v for s, v in numbers.items()}["l1"] == sp.Rational(45, 100)
    assert variant("ex1", 1).question("M22").expr == sp.Rational(17, 2)


@pytest.mark.parametrize("template", TEMPLATES)
def test_a_thousand_seeds_give_valid_distinct_variants(template):
    assert all(is_feasible(template, seed, points=3) for seed in SEEDS)
    draws = {repr(sorted((s.name, v) for s, v in draw(template, seed)[1].items())) for seed in SEEDS}
    assert len(draws) == len(SEEDS)


def test_every_family_is_drawn():
    for name, t in TEMPLATES.items():
        assert {draw(name, seed)[0] for seed in range(60)} == set(t.families), name


def test_seeds_out_of_range_are_refused():
    for seed in (-1, 2**32, True, 1.5):
        with pytest.raises(ValueError, match="seed must be an integer"):
            variant("ex1", seed)


def _numeric(expr, point):
    return complex(sp.N(expr.xreplace(point), 20))


@pytest.mark.parametrize("seed", range(5))
def test_optimal_velocity_matches_the_pseudoinverse(seed):
    # Independent route: eq. (4) of app.exercises.ex3 on the numeric M of the variant.
    v = variant("ex3", seed)
    preset, numbers = draw("ex3", seed)
    m = fam.model(preset)
    point = {**numbers, **dict(zip(m.q, (0.3, 0.4), strict=True)), fam.c_momentum: sp.Rational(3, 2)}
    M = np.array(m.M.xreplace(point).evalf(), dtype=float)
    expected = optimal_velocity_pseudoinverse(M, 1, [1.5])
    got = [_numeric(q.expr, point).real for q in v.questions]
    assert np.allclose(got, expected, rtol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_momentum_integral_matches_a_quadrature(seed):
    v = variant("ex2", seed)
    preset, numbers = draw("ex2", seed)
    m = fam.model(preset)
    a_, b_, k_, T_ = 0.2, 0.7, 0.3, 1.3
    ts = np.linspace(0.0, T_, 4001)
    q1 = a_ + b_ * (1 - np.cos(np.pi * ts / T_))
    dq1 = b_ * np.pi / T_ * np.sin(np.pi * ts / T_)
    column = [sp.lambdify(m.q, e, "numpy") for e in m.M.xreplace(numbers).col(0)]
    p = np.array([np.broadcast_to(f(q1, np.full_like(ts, k_)), ts.shape) for f in column]) * dq1
    h = np.trapezoid(p, ts, axis=1)
    point = {fam.a: a_, fam.b: b_, fam.k: k_, fam.T: T_}
    assert np.allclose([_numeric(q.expr, point).real for q in v.questions], h, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_minimum_time_saturates_tau1(seed):
    # Independent route: sample tau1 along (1) with T = T* and check its peak is tau_max1.
    v = variant("ex5", seed)
    preset, numbers = draw("ex5", seed)
    m = fam.model(preset)
    T_star = v.question("T_star").value
    b_, k_ = float(numbers[fam.b]), float(numbers[fam.k])
    ts = np.linspace(0.0, T_star, 2001)
    ddq1 = b_ * (np.pi / T_star) ** 2 * np.cos(np.pi * ts / T_star)
    M = np.array(m.M.xreplace(numbers).xreplace({m.q[1]: numbers[fam.k]}).evalf(), dtype=float)
    assert np.max(np.abs(M[0, 0] * ddq1)) == pytest.approx(float(numbers[fam.tau_max]), rel=1e-9)
    assert v.question("tau2_at_0").value == pytest.approx(M[1, 0] * ddq1[0], rel=1e-9)
    assert k_ == float(numbers[fam.k])


def test_holding_torque_is_gravity_at_the_pose():
    for seed in range(5):
        v = variant("ex4", seed)
        preset, numbers = draw("ex4", seed)
        m = fam.model(preset)
        bar = dict(zip(m.q, (numbers[s] for s in fam.holding_configuration(m)), strict=True))
        for i in range(m.n):
            assert v.question(f"tau{i + 1}_hold").value == pytest.approx(
                float(sp.N(v.question(f"g{i + 1}").expr.xreplace(bar))), rel=1e-12, abs=1e-12
            )
