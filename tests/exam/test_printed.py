"""The printed solution, checked: each recorded difference is real, every other formula agrees."""

import numpy as np
import sympy as sp

from app.printed import differences, printed_forms
from app.quantities import quantities


def random_points(expr_a, expr_b, n=25, seed=0):
    symbols = sorted(expr_a.free_symbols | expr_b.free_symbols, key=lambda x: x.name)
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield {sym: rng.uniform(0.2, 2.0) for sym in symbols}


def agree(a: sp.Basic, b: sp.Basic) -> bool:
    return all(abs(complex(sp.N((a - b).subs(p)))) < 1e-9 for p in random_points(a, b))


def test_every_recorded_difference_is_real():
    recorded = differences()
    assert {d.quantity for d in recorded} == {"Y12", "Y22", "tau2"}
    for d in recorded:
        assert not agree(d.printed, d.derived), d.quantity
        assert d.explanation


def test_every_formula_not_recorded_agrees_with_the_printed_one():
    recorded = {d.quantity for d in differences()}
    qs = quantities()
    printed = printed_forms()
    assert set(printed) == set(qs)
    for name, form in printed.items():
        if name not in recorded:
            assert agree(form, qs[name].expr), name
