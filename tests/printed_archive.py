"""Two archived exams of the course (Robotics 2, 2024-06-12 and 2024-07-08): robots and printed formulas.

Each exam's robot is a description as POST /api/robots/model takes it (docs/api.md),
using the exam's own names (a2, dc3, Ic2x, ...). The printed formulas are
transcribed here on purpose, as app/printed.py does for the seed exam: they are
the reference the engine is compared against, never what the app computes with,
so they live with the tests.
Where the printed text and the derivation differ, DIFFERENCES says why.
"""

from dataclasses import dataclass
from functools import cache

import sympy as sp

from app import robots
from app.robots.description import joint_symbols
from app.robots.parametrization import regressor


def _diagonal(*names: str) -> dict[str, str]:
    return dict(zip(("xx", "yy", "zz"), names, strict=True))


# The robots, keyed "<joints>-<exam date>".
ROBOTS: dict[str, dict] = {
    # 2024-06-12, Ex. 1 (Table 1). Only the kinetic energy is asked, so no gravity: then tau is
    # M(q) ddq + c, whose minimal parametrization is that of M(q) ddq (c is made of M's derivatives).
    "RRR-2024-06-12": {
        "name": "Spatial 3R robot (Robotics 2, 2024-06-12, Ex. 1)",
        "joints": [
            {"type": "R", "alpha": "pi/2", "a": 0, "d": 0, "theta": 0},
            {"type": "R", "alpha": 0, "a": "a2", "d": 0, "theta": 0},
            {"type": "R", "alpha": 0, "a": "a3", "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": [0, "dc1", 0], "inertia": _diagonal("Ic1x", "Ic1y", "Ic1x")},
            {"mass": "m2", "com": ["dc2 - a2", 0, 0], "inertia": _diagonal("Ic2x", "Ic2z", "Ic2z")},
            {"mass": "m3", "com": ["dc3 - a3", 0, 0], "inertia": _diagonal("Ic3x", "Ic3z", "Ic3z")},
        ],
        "gravity": [0, 0, 0],
        "parameters": {
            **{"a2": 0.5, "a3": 0.4, "dc1": 0.1, "dc2": 0.25, "dc3": 0.2, "m1": 5, "m2": 4, "m3": 3},
            **{"Ic1x": 0.05, "Ic1y": 0.03, "Ic2x": 0.01, "Ic2z": 0.08, "Ic3x": 0.008, "Ic3z": 0.04},
        },
    },
    # 2024-06-12, Ex. 4 (Fig. 2): a rail along the vertical z0 (gravity +z0, along q1), link 2 at q2.
    "PR-2024-06-12": {
        "name": "Planar PR robot under gravity (Robotics 2, 2024-06-12, Ex. 4)",
        "joints": [
            {"type": "P", "alpha": "-pi/2", "a": 0, "d": 0, "theta": 0},
            {"type": "R", "alpha": 0, "a": 0, "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": [0, 0, 0]},
            {"mass": "m2", "com": ["dc2", 0, 0], "inertia": {"zz": "Ic2"}},
        ],
        "gravity": [0, 0, "g0"],
        "parameters": {"dc2": 0.3, "m1": 4, "m2": 2, "Ic2": 0.06, "g0": 9.81},
    },
    # 2024-07-08, Ex. 1 (Fig. 4's DH table). The exam puts frame 3 at link 3's centre of mass
    # (a3 = dc3); here a3 = 0 and the centre of mass is at dc3 along x3, the same robot, so
    # that dc3 stays a dynamic parameter (a4 = m3 dc3) rather than a known length.
    "PRR-2024-07-08": {
        "name": "PRR robot under gravity (Robotics 2, 2024-07-08, Ex. 1)",
        "joints": [
            {"type": "P", "alpha": "-pi/2", "a": 0, "d": 0, "theta": 0},
            {"type": "R", "alpha": "pi/2", "a": 0, "d": "l2", "theta": 0},
            {"type": "R", "alpha": 0, "a": 0, "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": [0, "dc1", 0], "inertia": _diagonal("Ic1xx", "Ic1yy", "Ic1zz")},
            {"mass": "m2", "com": [0, "dc2 - l2", 0], "inertia": _diagonal("Ic2xx", "Ic2yy", "Ic2zz")},
            {"mass": "m3", "com": ["dc3", 0, 0], "inertia": _diagonal("Ic3xx", "Ic3yy", "Ic3zz")},
        ],
        "gravity": [0, 0, "-g0"],
        "parameters": {
            **{"l2": 0.4, "dc1": 0.1, "dc2": 0.2, "dc3": 0.15, "m1": 5, "m2": 3, "m3": 2, "g0": 9.81},
            **{"Ic1xx": 0.02, "Ic1yy": 0.03, "Ic1zz": 0.02, "Ic2xx": 0.01, "Ic2yy": 0.04, "Ic2zz": 0.04},
            **{"Ic3xx": 0.002, "Ic3yy": 0.015, "Ic3zz": 0.015},
        },
    },
}

# 2024-07-08, Ex. 4 (the Pendubot, eq. (20)) is the planar 2R in a vertical plane: the "2R" preset.
PENDUBOT = "2R"


@cache
def description(key: str) -> robots.Description:
    """One archived robot (or a preset), validated."""
    return robots.robot(ROBOTS.get(key, key))


def _names(key: str) -> dict[str, sp.Symbol]:
    d = description(key)
    q, dq, ddq = joint_symbols(d.n)
    return {**d.symbols, **{str(v): v for v in (*q, *dq, *ddq)}}


@cache
def printed_coefficients(key: str) -> tuple[sp.Expr, ...]:
    """The dynamic coefficients as the printed solution defines them."""
    x = _names(key)
    if key == "RRR-2024-06-12":
        return (
            x["Ic1y"] + x["Ic2x"] + x["Ic3x"],
            x["Ic2z"] + x["m2"] * x["dc2"] ** 2 - x["Ic2x"] + x["m3"] * x["a2"] ** 2,
            x["Ic3z"] + x["m3"] * x["dc3"] ** 2 - x["Ic3x"],
            x["Ic2z"] + x["m2"] * x["dc2"] ** 2 + x["Ic3z"] + x["m3"] * (x["a2"] ** 2 + x["dc3"] ** 2),
            x["m3"] * x["a2"] * x["dc3"],
            x["Ic3z"] + x["m3"] * x["dc3"] ** 2,
        )
    if key == "PRR-2024-07-08":
        return (
            x["m1"] + x["m2"] + x["m3"],
            x["Ic2yy"] + x["Ic3xx"],
            x["Ic3yy"] - x["Ic3xx"] + x["m3"] * x["dc3"] ** 2,
            x["m3"] * x["dc3"],
            x["Ic3zz"] + x["m3"] * x["dc3"] ** 2,
        )
    if key == PENDUBOT:
        # Not printed in this exam ("see the lecture slides"), except a4 in (22): the course's 2R coefficients.
        return (
            x["I1"] + x["m1"] * x["dc1"] ** 2 + x["I2"] + x["m2"] * (x["l1"] ** 2 + x["dc2"] ** 2),
            x["m2"] * x["l1"] * x["dc2"],
            x["I2"] + x["m2"] * x["dc2"] ** 2,
            x["g0"] * (x["m1"] * x["dc1"] + x["m2"] * x["l1"]),
            x["g0"] * x["m2"] * x["dc2"],
        )
    raise KeyError(key)


@cache
def printed_forms(key: str) -> dict[str, sp.Basic]:
    """Each printed quantity of one robot (M_ij, c_i, g_i, T_i, Y_ij), in the description's symbols."""
    x = _names(key)
    s = {i: sp.sin(x[f"q{i}"]) for i in (1, 2, 3) if f"q{i}" in x}
    c = {i: sp.cos(x[f"q{i}"]) for i in (1, 2, 3) if f"q{i}" in x}
    dq = {i: x[f"dq{i}"] for i in (1, 2, 3) if f"q{i}" in x}
    ddq = {i: x[f"ddq{i}"] for i in (1, 2, 3) if f"q{i}" in x}
    half = sp.Rational(1, 2)
    if key == "RRR-2024-06-12":
        r1, r2, r3, r4, r5, r6 = printed_coefficients(key)
        c23 = sp.cos(x["q2"] + x["q3"])
        s23 = sp.sin(x["q2"] + x["q3"])
        m3, a2, dc2, dc3 = x["m3"], x["a2"], x["dc2"], x["dc3"]
        Ic2x, Ic2z, Ic3x, Ic3z = x["Ic2x"], x["Ic2z"], x["Ic3x"], x["Ic3z"]
        return {
            "T1": half * x["Ic1y"] * dq[1] ** 2,
            "T2": half * (Ic2x * s[2] ** 2 + (Ic2z + x["m2"] * dc2**2) * c[2] ** 2) * dq[1] ** 2
            + half * (Ic2z + x["m2"] * dc2**2) * dq[2] ** 2,
            "T3": half * (Ic3x * s23**2 + Ic3z * c23**2 + m3 * (a2 * c[2] + dc3 * c23) ** 2) * dq[1] ** 2
            + half * m3 * a2**2 * dq[2] ** 2
            + half * (Ic3z + m3 * dc3**2) * (dq[2] + dq[3]) ** 2
            + half * (2 * m3 * a2 * dc3 * c[3] * dq[2] * (dq[2] + dq[3])),
            "M11": r1 + r2 * c[2] ** 2 + r3 * c23**2 + 2 * r5 * c[2] * c23,
            "M12": sp.Integer(0),
            "M13": sp.Integer(0),
            "M22": r4 + 2 * r5 * c[3],
            "M23": r6 + r5 * c[3],
            "M33": r6,
            "Y11": ddq[1],
            "Y12": c[2] ** 2 * ddq[1],
            "Y13": c23**2 * ddq[1],
            "Y14": sp.Integer(0),
            "Y15": 2 * c[2] * c23 * ddq[1],
            "Y16": sp.Integer(0),
            "Y21": sp.Integer(0),
            "Y22": sp.Integer(0),
            "Y23": sp.Integer(0),
            "Y24": ddq[2],
            "Y25": c[3] * (2 * ddq[2] + ddq[3]),
            "Y26": ddq[3],
            "Y31": sp.Integer(0),
            "Y32": sp.Integer(0),
            "Y33": sp.Integer(0),
            "Y34": sp.Integer(0),
            "Y35": c[2] * ddq[2],
            "Y36": ddq[2] + ddq[3],
        }
    if key == "PR-2024-06-12":
        m1, m2, dc2, g0 = x["m1"], x["m2"], x["dc2"], x["g0"]
        return {
            "M11": m1 + m2,
            "M12": -m2 * dc2 * c[2],
            "M22": x["Ic2"] + m2 * dc2**2,
            "c1": m2 * dc2 * s[2] * dq[2] ** 2,
            "c2": sp.Integer(0),
            "g1": -g0 * (m1 + m2),
            "g2": g0 * m2 * dc2 * c[2],
        }
    if key == "PRR-2024-07-08":
        a1, a2, a3, a4, a5 = printed_coefficients(key)
        m3, dc3, g0 = x["m3"], x["dc3"], x["g0"]
        Ic3xx, Ic3yy, Ic3zz = x["Ic3xx"], x["Ic3yy"], x["Ic3zz"]
        acc1 = ddq[1] + g0
        return {
            "T1": half * x["m1"] * dq[1] ** 2,
            "T2": half * x["m2"] * dq[1] ** 2 + half * x["Ic2yy"] * dq[1] ** 2,
            "T3": half
            * m3
            * (
                (c[2] * dq[1] - dc3 * c[3] * dq[2]) ** 2
                + (s[2] * s[3] * dq[1] - dc3 * dq[3]) ** 2
                + s[2] ** 2 * c[3] ** 2 * dq[1] ** 2
            )
            + half * ((Ic3xx * s[3] ** 2 + Ic3yy * c[3] ** 2) * dq[2] ** 2 + Ic3zz * dq[3] ** 2),
            "M11": x["m1"] + x["m2"] + m3,
            "M12": -m3 * dc3 * c[2] * c[3],
            "M13": m3 * dc3 * s[2] * s[3],
            "M22": x["Ic2yy"] + Ic3xx + (Ic3yy - Ic3xx + m3 * dc3**2) * c[3] ** 2,
            "M23": sp.Integer(0),
            "M33": Ic3zz + m3 * dc3**2,
            "c1": a4 * (s[2] * c[3] * (dq[2] ** 2 + dq[3] ** 2) + 2 * c[2] * s[3] * dq[2] * dq[3]),
            "c2": -2 * a3 * s[3] * c[3] * dq[2] * dq[3],
            "c3": a3 * s[3] * c[3] * dq[2] ** 2,
            "g1": a1 * g0,
            "g2": -a4 * g0 * c[2] * c[3],
            "g3": a4 * g0 * s[2] * s[3],
            "Y11": acc1,
            "Y12": sp.Integer(0),
            "Y13": sp.Integer(0),
            "Y14": s[2] * c[3] * (dq[2] ** 2 + dq[3] ** 2)
            + 2 * c[2] * s[3] * dq[2] * dq[3]
            - c[2] * c[3] * ddq[2]
            + s[2] * s[3] * ddq[3],
            "Y15": sp.Integer(0),
            "Y21": sp.Integer(0),
            "Y22": ddq[2],
            "Y23": c[3] * ddq[2] - 2 * s[3] * c[3] * dq[2] * dq[3],
            "Y24": -acc1 * c[2] * c[3],
            "Y25": sp.Integer(0),
            "Y31": sp.Integer(0),
            "Y32": sp.Integer(0),
            "Y33": s[3] * c[3] * dq[2] ** 2,
            "Y34": acc1 * s[2] * s[3],
            "Y35": ddq[3],
        }
    if key == PENDUBOT:
        a1, a2, a3, a4, a5 = printed_coefficients(key)
        c12 = sp.cos(x["q1"] + x["q2"])
        return {
            "M11": a1 + 2 * a2 * c[2],
            "M12": a3 + a2 * c[2],
            "M22": a3,
            "c1": -a2 * s[2] * (ddq[2] ** 2 + 2 * dq[1] * dq[2]),
            "c2": a2 * s[2] * ddq[1] ** 2,
            "g1": a4 * c[1] + a5 * c12,
            "g2": a5 * c12,
        }
    raise KeyError(key)


@cache
def printed_regressor(key: str) -> sp.Matrix:
    """The Y that combines the printed coefficients into the engine's tau (M(q) ddq alone for 2024-06-12)."""
    d = description(key)
    m = robots.model(d)
    # 2024-06-12 parametrizes the inertial term M(q) ddq only; 2024-07-08 all of tau.
    tau = m.M * sp.Matrix(m.ddq) if key == "RRR-2024-06-12" else m.tau
    dynamic = tuple(d.symbols[k] for k in d.dynamic_names)
    return regressor(tau, sp.Matrix(printed_coefficients(key)), dynamic)


def derived_form(key: str, quantity: str) -> sp.Basic:
    """The engine's value of one printed quantity (M_ij, c_i, g_i, T_i; Y_ij in the printed coefficients)."""
    m = robots.model(description(key))
    kind, index = quantity[0], [int(k) - 1 for k in quantity[1:]]
    if kind == "Y":
        return printed_regressor(key)[index[0], index[1]]
    if kind == "T":
        return m[quantity]
    return m[kind][tuple(index)] if kind == "M" else m[kind][index[0]]


@dataclass(frozen=True)
class Difference:
    """A printed formula of an archived exam that the derivation contradicts."""

    robot: str
    quantity: str
    printed: sp.Basic
    derived: sp.Basic
    explanation: str


# (robot, quantity) whose printed form is wrong, with the reason in a sentence a student can use.
EXPLANATIONS: dict[tuple[str, str], str] = {
    ("RRR-2024-06-12", "Y35"): (
        "The printed Y35 has c2 ddq2 where c3 ddq2 is right: M32 = rho6 + rho5 c3 multiplies ddq2 "
        "in the third row, and no c2 appears in that row of M."
    ),
    ("PRR-2024-07-08", "T2"): (
        "The printed T2 has (1/2) Ic2,yy dq1^2 where (1/2) Ic2,yy dq2^2 is right: link 2 turns with "
        "joint 2, and the printed M22 = Ic2,yy + ... agrees."
    ),
    ("PRR-2024-07-08", "T3"): (
        "The printed T3 squares (s2 s3 dq1 - dc3 dq3) where the printed 3v_c3 has (s2 s3 dq1 + dc3 dq3): "
        "with the minus, M13 would be -m3 dc3 s2 s3, but the printed M13 = +m3 dc3 s2 s3 is right."
    ),
    ("PRR-2024-07-08", "Y23"): (
        "The printed Y23 has c3 ddq2 where c3^2 ddq2 is right: M22 = a2 + a3 c3^2, so a3 multiplies "
        "c3^2 ddq2 in tau2."
    ),
    (PENDUBOT, "c1"): (
        "The printed c1 has ddq2^2 where dq2^2 is right: Coriolis and centrifugal terms are quadratic "
        "in the velocities, c1 = -a2 s2 (dq2^2 + 2 dq1 dq2)."
    ),
    (PENDUBOT, "c2"): (
        "The printed c2 has ddq1^2 where dq1^2 is right: the centrifugal term of joint 2 is a2 s2 dq1^2."
    ),
}


@cache
def differences() -> list[Difference]:
    """Every recorded difference between the archived printed solutions and the derivation."""
    return [
        Difference(robot, quantity, printed_forms(robot)[quantity], derived_form(robot, quantity), why)
        for (robot, quantity), why in EXPLANATIONS.items()
    ]
