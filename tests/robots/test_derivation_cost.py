"""What the symbolic derivation is offered for (its cost, not its joints), and its laziness: results stay
in the polynomial ring until someone asks for them as sympy (a page, the API's steps, lambdify).

The independent route for the larger robots' models is Pinocchio's recursive Newton-Euler (rnea).
"""

import copy
import pickle

import numpy as np
import pytest
import sympy as sp

from app import robots
from app.robots import derivation
from app.robots.derivation import Intractable, derive
from app.robots.newton_euler import NewtonEuler
from app.robots.pinocchio_chain import pinocchio_model
from app.robots.trig import TrigRing
from bench.pinocchio_robot import puma_like
from tests.lab.test_robot_lab_numeric import planar_5r


def plain_5r() -> dict:
    """The 4R preset with a fifth link like its others (refused by joint count before)."""
    d = copy.deepcopy(robots.preset("4R")) | {"name": "Planar 5R"}
    d["joints"].append({"type": "R", "alpha": 0, "a": "l5", "d": 0, "theta": 0})
    d["links"].append({"mass": "m5", "com": ["dc5 - l5", 0, 0], "inertia": {"zz": "I5"}})
    d["parameters"] |= {"l5": 0.2, "dc5": 0.1, "m5": 1.0, "I5": 0.0033}
    return d


def full_puma(three_terms: bool) -> dict:
    """The PUMA-like 6R with every mass, centre of mass and inertia a name of its own (full inertia
    tensors), and with `three_terms` each centre of mass's coordinate a 3-term polynomial of them."""
    d = puma_like()
    for i, link in enumerate(d["links"], 1):
        x, y, z = f"x{i}", f"y{i}", f"z{i}"
        I = {k: f"I{k}{i}" for k in ("xx", "yy", "zz", "xy", "xz", "yz")}
        d["parameters"] |= {f"m{i}": link["mass"], x: 0.01, y: 0.02, z: 0.03}
        d["parameters"] |= {I[k]: link["inertia"][k] for k in ("xx", "yy", "zz")}
        d["parameters"] |= {I[k]: 1e-5 for k in ("xy", "xz", "yz")}
        link["mass"] = f"m{i}"
        link["com"] = (
            [f"{x} - {y} + {z}", f"{x} + {y} - {z}", f"{z} - {x} + {y}"] if three_terms else [x, y, z]
        )
        link["inertia"] = I
    d["name"] = "PUMA-like 6R, every entry symbolic"
    return d


@pytest.mark.slow
@pytest.mark.parametrize("spec", [plain_5r, puma_like], ids=["planar 5R", "PUMA-like 6R"])
def test_the_5r_and_the_puma_like_6r_derive_and_their_tau_is_pinocchio_s(spec):
    d = robots.robot(spec())
    m = derive(d)
    assert m.n == d.n and m.r > 0
    tau = sp.lambdify((*m.q, *m.dq, *m.ddq, *m.parameters), list(m.tau), "numpy", cse=True)
    values = [d.values[p.name] for p in m.parameters]
    import pinocchio as pin

    model = pinocchio_model(d)
    data = model.createData()
    rng = np.random.default_rng(29)
    for _ in range(5):
        q, dq, ddq = (rng.uniform(-2, 2, d.n) for _ in range(3))
        ours = np.array(tau(*q, *dq, *ddq, *values), dtype=float)
        np.testing.assert_allclose(ours, pin.rnea(model, data, q, dq, ddq), rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    ("spec", "why"),
    [
        pytest.param(  # its kinetic energy is multiplied out first: 1-5 s
            lambda: full_puma(False), "the terms of M(q) up to 2500", marks=pytest.mark.slow
        ),
        (lambda: full_puma(True), "the pairs of terms its kinetic energy multiplies up to 1000000"),
        (planar_5r, "the pairs of terms its kinetic energy multiplies up to 1000000"),
    ],
    ids=["6R, full inertia tensors", "6R, and 3-term centres of mass", "5R, 3-term centres of mass"],
)
def test_a_robot_whose_derivation_would_take_minutes_is_refused_naming_why(spec, why):
    d = robots.robot(spec())
    with pytest.raises(Intractable) as refused:
        derive(d)
    message = str(refused.value)
    assert why in message and "this robot's are" in message, message
    assert "POST /api/robots/dynamics still computes M, c, g and tau numerically" in message


@pytest.fixture
def conversions(monkeypatch):
    """How many ring elements were converted to sympy (TrigRing.to_expr called) since the test began."""
    calls = []
    convert = TrigRing.to_expr

    def counted(self, p):
        calls.append(p)
        return convert(self, p)

    monkeypatch.setattr(TrigRing, "to_expr", counted)
    return calls


def test_deriving_converts_nothing_nobody_asked_for(conversions):
    m = derive(robots.robot("3R"))
    assert len(conversions) == 0
    M = m.M
    assert len(conversions) == m.n * m.n  # M's entries, and nothing else
    assert m.M is M and len(conversions) == m.n * m.n  # made once
    _ = m.steps["C1"].latex
    assert len(conversions) == 2 * m.n * m.n
    # what lambdify and the 3D lab need (tau, the n + 1 frames' 4 x 4 entries), still not the other steps
    _ = m.tau, m.frames
    assert len(conversions) == 2 * m.n * m.n + m.n + 16 * (m.n + 1)


def test_a_lazy_model_pickles_and_gives_the_same_expressions_after(conversions):
    m = derive(robots.robot("3R-spatial"))
    _ = m.M  # one step made before pickling: kept made
    copied = pickle.loads(pickle.dumps(m))
    made = len(conversions)
    assert copied.M == m.M and len(conversions) == made
    for key, st in m.steps.items():
        assert copied.steps[key].expr == st.expr, key
    assert copied.frames == m.frames and copied.coms == m.coms and copied.tool == m.tool
    assert copied.Y == m.Y and copied.coefficients == m.coefficients


def test_the_derivation_s_limit_is_not_a_joint_count():
    assert not hasattr(derivation, "MAX_PLANAR_JOINTS") and not hasattr(derivation, "MAX_SPATIAL_JOINTS")


def test_a_robot_given_in_numbers_only_has_one_state_numbers():
    """No parameter names (a numeric 6R derives now): the one-state functions get an empty group."""
    two = {
        "name": "numeric 2R",
        "joints": [{"type": "R", "alpha": 0, "a": 0.3, "d": 0, "theta": 0} for _ in range(2)],
        "links": [{"mass": 1.0, "com": [-0.15, 0, 0], "inertia": {"zz": 0.01}} for _ in range(2)],
    }
    d = robots.robot(two)
    f = robots.compiled(d)
    q, dq, ddq = np.array([0.1, 0.2]), np.array([0.3, -0.4]), np.array([0.5, 0.6])
    reference = NewtonEuler(d)
    np.testing.assert_allclose(f.M(q, d.values), reference.M(q), atol=1e-12)
    np.testing.assert_allclose(f.tau(q, dq, ddq, d.values), reference.tau(q, dq, ddq), atol=1e-12)
