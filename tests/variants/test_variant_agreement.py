"""A variant's robot, figure, lab and text tell one story: ex5's horizontal plane has no gravity anywhere.

The lab's robot is read back from the lab's own address; its torques come from Newton-Euler (not the
Lagrangian the answers were derived from), with gravity on, as the lab computes them.
"""

import numpy as np
import pytest

from app.page.variants import figure, lab_url
from app.robots.newton_euler import NewtonEuler
from app.services.lab_address import description_at
from app.variants.variant import TEMPLATES, variant


def seeds_per_family(template: str, count: int = 60) -> dict[str, int]:
    found: dict[str, int] = {}
    for seed in range(count):
        found.setdefault(variant(template, seed).robot, seed)
    assert set(found) == set(TEMPLATES[template].families), found
    return found


@pytest.mark.parametrize(("robot", "seed"), sorted(seeds_per_family("ex5").items()))
# The family, in the test's id.
def test_ex5_lab_robot_has_no_gravity_and_gives_the_answers(robot, seed):  # noqa: ARG001
    v = variant("ex5", seed)
    assert "horizontal plane (no gravity)" in v.statement
    assert "vertical plane." not in v.data  # a family named after a vertical plane says it lies flat here
    robot_of_lab = description_at(lab_url(v))
    lab, n = NewtonEuler(robot_of_lab), robot_of_lab.n
    rng = np.random.default_rng(seed)
    for q in rng.uniform(-1.5, 1.5, size=(5, n)):
        assert np.allclose(lab.tau(q, np.zeros(n), np.zeros(n)), 0.0, atol=1e-12), q  # g(q) = 0

    # Along q1 = a + b (1 - cos(pi t / T*)), the others at k: |tau1| = tau_max at t = 0 and t = T*.
    T = v.question("T_star").value
    a, b, k = 0.3, float(v.values["b"]), float(v.values["k"])
    for t, tau2_name in ((0.0, "tau2_at_0"), (T, "tau2_at_T")):
        q = np.array([a + b * (1 - np.cos(np.pi * t / T)), *[k] * (n - 1)])
        ddq = np.array([b * (np.pi / T) ** 2 * np.cos(np.pi * t / T), *[0.0] * (n - 1)])
        tau = lab.tau(q, np.zeros(n), ddq)
        assert abs(tau[0]) == pytest.approx(float(v.values["tau_max1"]), rel=1e-9)
        assert tau[1] == pytest.approx(v.question(tau2_name).value, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("seed", sorted(seeds_per_family("ex5").values()))
def test_ex5_figure_draws_no_gravity(seed):
    svg = figure(variant("ex5", seed))
    assert 'class="gravity"' not in svg and "No gravity." in svg


@pytest.mark.parametrize("template", ["ex1", "ex4"])
def test_other_templates_keep_their_gravity(template):
    for seed in seeds_per_family(template).values():
        v = variant(template, seed)
        if "g0" in v.values:
            assert float(v.values["g0"]) == pytest.approx(9.81)
