"""robots.skeleton (numeric DH chain) against the symbolic model's frames, centres of mass and tool."""

import numpy as np
import pytest

from app import robots


@pytest.mark.parametrize("name", ["rp-2024-09-19", "3R", "PRP", "3R-spatial", "RRP-polar"])
def test_skeleton_matches_the_derived_kinematics(name):
    d = robots.robot(name)
    m = robots.model(d)
    q = np.linspace(0.3, 0.9, d.n)
    subs = {**d.numeric_values(), **dict(zip(m.q, q, strict=True))}

    def num(matrix):
        return np.array(matrix.xreplace(subs).evalf(), dtype=float)

    sk = robots.skeleton(d, q)
    assert np.allclose(sk.origins, [num(T)[:3, 3] for T in m.frames])
    assert np.allclose(sk.z_axes, [num(T)[:3, 2] for T in m.frames])
    assert np.allclose(sk.coms, [num(p).ravel() for p in m.coms])
    assert np.allclose(sk.tool, num(m.tool).ravel())


def test_skeleton_follows_overridden_values():
    d = robots.robot("2R")
    assert np.allclose(robots.skeleton(d, [0, 0], {"l1": 1.0, "l2": 2.0}).tool, [3.0, 0, 0])
