"""Hypothesis strategies for random serial robots, as descriptions in JSON (as /api/robots/ takes them, docs/api.md).

A drawn robot has 1 to 3 joints, each R or P, with DH twist alpha in {0, pi/2, -pi/2};
theta in {0, pi/2, -pi/2, pi}; a and d are 0, a number, or a named length; each link has a
named mass, a centre of mass whose components are 0 or names, and an
inertia tensor that is positive definite at the drawn values (named diagonal,
named full or numeric full); gravity is along one axis of frame 0, oblique or
absent. Every value is a multiple of 1/10 (or 1/100), so failures print readably.
"""

import numpy as np
from hypothesis import strategies as st

ALPHAS = (0, "pi/2", "-pi/2")
# Angles whose sine and cosine are rational: the engine derives symbolically only those (others,
# like 0.4 rad or a named angle, are refused as Intractable; see test_robots_oracle).
THETAS = (0, "pi/2", "-pi/2", "pi")
GRAVITIES = (
    [0, 0, "-g0"],
    [0, "-g0", 0],
    ["-g0", 0, 0],
    [0, 0, 0],
    [1.5, -2.5, "-g0"],
)
INERTIA_KINDS = ("named diagonal", "named full", "numeric full")
KINDS = ("zero", "number", "name")
# A centre of mass is 0 or named: a numeric offset beside a named DH length makes the engine's
# regressor rational in that length, which it refuses (see test_robots_oracle's xfail).
COM_KINDS = ("zero", "name")


def _tenths(low: int, high: int) -> st.SearchStrategy[float]:
    return st.integers(low, high).map(lambda k: k / 10)


@st.composite
def _entry(
    draw, name: str, values: dict, numbers: st.SearchStrategy, named: st.SearchStrategy, kinds=KINDS
) -> object:
    """0, a number, or the name `name` with a drawn value."""
    kind = draw(st.sampled_from(kinds))
    if kind == "zero":
        return 0
    if kind == "number":
        return draw(numbers)
    values[name] = draw(named)
    return name


@st.composite
def _inertia(draw, i: int, values: dict) -> dict:
    """A positive definite inertia tensor about the centre of mass, components in frame i."""
    kind = draw(st.sampled_from(INERTIA_KINDS))
    if kind == "named diagonal":
        out = {}
        for axis in ("xx", "yy", "zz"):
            name = f"J{i}{axis[0]}"
            values[name] = draw(st.integers(1, 20)) / 100
            out[axis] = name
        return out
    # A = L L^T + 0.02 I with L drawn: positive definite, and still so after rounding to 1/1000.
    L = np.array(draw(st.lists(st.integers(-10, 10), min_size=9, max_size=9)), dtype=float).reshape(3, 3) / 50
    A = np.round(L @ L.T + 0.02 * np.eye(3), 3)
    components = {"xx": A[0, 0], "yy": A[1, 1], "zz": A[2, 2], "xy": A[0, 1], "xz": A[0, 2], "yz": A[1, 2]}
    if kind == "numeric full":
        return {k: float(v) for k, v in components.items() if v != 0}
    out = {}
    for k, v in components.items():
        name = f"J{i}{k}"
        values[name] = float(v)
        out[k] = name
    return out


@st.composite
def dh_robots(draw) -> dict:
    """A random robot description with 1 to 3 joints (a description's JSON)."""
    n = draw(st.sampled_from((3, 2, 1)))  # three joints first: the richest case is the most drawn
    values: dict[str, float] = {}
    joints, links = [], []
    for i in range(1, n + 1):
        kind = draw(st.sampled_from("RP"))
        joints.append(
            {
                "type": kind,
                "alpha": draw(st.sampled_from(ALPHAS)),
                "a": draw(_entry(f"a{i}", values, _tenths(1, 6), _tenths(2, 8))),
                "d": draw(_entry(f"d{i}", values, _tenths(1, 6), _tenths(2, 8))),
                "theta": draw(st.sampled_from(THETAS)),
            }
        )
        values[f"m{i}"] = draw(_tenths(5, 40))
        com = [
            draw(_entry(f"r{i}{axis}", values, _tenths(-4, 4), _tenths(-4, 4).filter(bool), COM_KINDS))
            for axis in "xyz"
        ]
        links.append({"mass": f"m{i}", "com": com, "inertia": draw(_inertia(i, values))})
    gravity = draw(st.sampled_from(GRAVITIES))
    if "-g0" in gravity:
        values["g0"] = 9.81
    tool = [draw(st.sampled_from((0, 0.1))), 0, draw(st.sampled_from((0, 0.2)))]
    return {
        "name": f"random {''.join(j['type'] for j in joints)} robot",
        "joints": joints,
        "links": links,
        "gravity": list(gravity),
        "tool": tool,
        "parameters": values,
    }
