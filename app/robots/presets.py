"""The course's robots as descriptions (docs/api.md, "Robots"), named by their joint strings.

Conventions, as in the course's exams: a planar robot whose first joint is
revolute moves in the (x0, y0) plane with gravity along -y0; one whose first
joint is prismatic slides along a horizontal rail z0 and moves in the (z0, x0)
plane, with x0 pointing up (gravity along -x0). Link i's centre of mass lies
dc_i from joint i along the link, I_i is its inertia about the axis normal to the
plane. Values are those of a table-top arm: half-metre links, a few kilograms.
"""

from copy import deepcopy

EXAM = "rp-2024-09-19"


def _planar_nr(n: int) -> dict:
    lengths = [0.5, 0.4, 0.3, 0.25][:n]
    masses = [5, 4, 3, 2][:n]
    joints = [{"type": "R", "alpha": 0, "a": f"l{i}", "d": 0, "theta": 0} for i in range(1, n + 1)]
    links = [
        {"mass": f"m{i}", "com": [f"dc{i} - l{i}", 0, 0], "inertia": {"zz": f"I{i}"}} for i in range(1, n + 1)
    ]
    parameters: dict[str, float] = {}
    for i in range(1, n + 1):
        length, mass = lengths[i - 1], masses[i - 1]
        parameters |= {
            f"l{i}": length,
            f"dc{i}": length / 2,
            f"m{i}": mass,
            f"I{i}": round(mass * length**2 / 12, 4),
        }
    return {
        "name": f"Planar {n}R robot in a vertical plane",
        "description": f"{n} revolute joints with parallel axes, links of lengths "
        + ", ".join(f"l{i}" for i in range(1, n + 1))
        + ", moving under gravity",
        "joints": joints,
        "links": links,
        "gravity": [0, "-g0", 0],
        "tool": [0, 0, 0],
        "parameters": {**parameters, "g0": 9.81},
    }


PRESETS: dict[str, dict] = {
    EXAM: {
        "name": "RP robot with an offset at the base (Robotics 2, 2024-09-19)",
        "description": "The exam's robot: a revolute joint, then a prismatic one normal to link 1, offset l1",
        "joints": [
            {"type": "R", "alpha": "pi/2", "a": "l1", "d": 0, "theta": 0},
            {"type": "P", "alpha": 0, "a": 0, "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": ["dc1 - l1", 0, 0], "inertia": {"yy": "I1"}},
            {"mass": "m2", "com": [0, 0, 0], "inertia": {"yy": "I2"}},
        ],
        "gravity": [0, "-g0", 0],
        "tool": [0, 0, "l2"],
        "parameters": {
            "l1": 0.5,
            "l2": 0.2,
            "dc1": 0.25,
            "m1": 5,
            "m2": 3,
            "I1": 0.1,
            "I2": 0.05,
            "g0": 9.81,
        },
    },
    "2R": _planar_nr(2),
    "3R": _planar_nr(3),
    "4R": _planar_nr(4),
    "PR": {
        "name": "Planar PR robot (a cart with a pendulum arm)",
        "description": "A cart on a horizontal rail (q1) carrying a revolute arm (q2, from the vertical)",
        "joints": [
            {"type": "P", "alpha": "pi/2", "a": 0, "d": 0, "theta": 0},
            {"type": "R", "alpha": 0, "a": "l2", "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": [0, 0, 0]},
            {"mass": "m2", "com": ["dc2 - l2", 0, 0], "inertia": {"zz": "I2"}},
        ],
        "gravity": ["-g0", 0, 0],
        "tool": [0, 0, 0],
        "parameters": {"l2": 0.5, "dc2": 0.25, "m1": 4, "m2": 2, "I2": 0.04, "g0": 9.81},
    },
    "PP": {
        "name": "Planar PP robot (a gantry)",
        "description": "A cart on a horizontal rail (q1) carrying a vertical slider (q2)",
        "joints": [
            {"type": "P", "alpha": "pi/2", "a": 0, "d": 0, "theta": "pi/2"},
            {"type": "P", "alpha": 0, "a": 0, "d": 0, "theta": 0},
        ],
        "links": [{"mass": "m1", "com": [0, 0, 0]}, {"mass": "m2", "com": [0, 0, 0]}],
        "gravity": ["-g0", 0, 0],
        "tool": [0, 0, 0],
        "parameters": {"m1": 5, "m2": 2, "g0": 9.81},
    },
    "RPR": {
        "name": "Planar RPR robot (a telescopic arm with a wrist link)",
        "description": "A revolute base (q1), a prismatic joint along the arm (q2), a revolute wrist (q3)",
        "joints": [
            {"type": "R", "alpha": "pi/2", "a": 0, "d": 0, "theta": "pi/2"},
            {"type": "P", "alpha": "-pi/2", "a": 0, "d": 0, "theta": 0},
            {"type": "R", "alpha": 0, "a": "l3", "d": 0, "theta": "-pi/2"},
        ],
        "links": [
            {"mass": "m1", "com": [0, 0, 0], "inertia": {"yy": "I1"}},
            {"mass": "m2", "com": [0, "dc2", 0], "inertia": {"zz": "I2"}},
            {"mass": "m3", "com": ["dc3 - l3", 0, 0], "inertia": {"zz": "I3"}},
        ],
        "gravity": [0, "-g0", 0],
        "tool": [0, 0, 0],
        "parameters": {
            **{"dc2": 0.2, "l3": 0.3, "dc3": 0.15, "m1": 4, "m2": 3, "m3": 1.5},
            **{"I1": 0.05, "I2": 0.04, "I3": 0.01, "g0": 9.81},
        },
    },
    "PRR": {
        "name": "Planar PRR robot (a cart with a two-link arm)",
        "description": "A cart on a horizontal rail (q1) carrying a planar 2R arm (q2, q3)",
        "joints": [
            {"type": "P", "alpha": "pi/2", "a": 0, "d": 0, "theta": 0},
            {"type": "R", "alpha": 0, "a": "l2", "d": 0, "theta": 0},
            {"type": "R", "alpha": 0, "a": "l3", "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": [0, 0, 0]},
            {"mass": "m2", "com": ["dc2 - l2", 0, 0], "inertia": {"zz": "I2"}},
            {"mass": "m3", "com": ["dc3 - l3", 0, 0], "inertia": {"zz": "I3"}},
        ],
        "gravity": ["-g0", 0, 0],
        "tool": [0, 0, 0],
        "parameters": {
            **{"l2": 0.4, "dc2": 0.2, "l3": 0.3, "dc3": 0.15, "m1": 5, "m2": 3, "m3": 2},
            **{"I2": 0.04, "I3": 0.015, "g0": 9.81},
        },
    },
    "PPR": {
        "name": "Planar PPR robot (a gantry with a revolute tool link)",
        "description": "A cart on a horizontal rail (q1), a vertical slider (q2), a revolute link (q3)",
        "joints": [
            {"type": "P", "alpha": "pi/2", "a": 0, "d": 0, "theta": "pi/2"},
            {"type": "P", "alpha": "pi/2", "a": 0, "d": 0, "theta": "pi/2"},
            {"type": "R", "alpha": 0, "a": "l3", "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": [0, 0, 0]},
            {"mass": "m2", "com": [0, 0, 0]},
            {"mass": "m3", "com": ["dc3 - l3", 0, 0], "inertia": {"zz": "I3"}},
        ],
        "gravity": ["-g0", 0, 0],
        "tool": [0, 0, 0],
        "parameters": {"l3": 0.4, "dc3": 0.2, "m1": 5, "m2": 3, "m3": 2, "I3": 0.03, "g0": 9.81},
    },
    "PRP": {
        "name": "Planar PRP robot (a cart with a rotating telescopic arm)",
        "description": "A cart on a horizontal rail (q1), a revolute joint (q2), a prismatic joint along the arm (q3)",
        "joints": [
            {"type": "P", "alpha": "pi/2", "a": 0, "d": 0, "theta": 0},
            {"type": "R", "alpha": "pi/2", "a": 0, "d": 0, "theta": "pi/2"},
            {"type": "P", "alpha": 0, "a": 0, "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": [0, 0, 0]},
            {"mass": "m2", "com": [0, 0, "dc2"], "inertia": {"yy": "I2"}},
            {"mass": "m3", "com": [0, 0, 0], "inertia": {"yy": "I3"}},
        ],
        "gravity": ["-g0", 0, 0],
        "tool": [0, 0, "l3"],
        "parameters": {
            "dc2": 0.15,
            "l3": 0.2,
            "m1": 5,
            "m2": 2,
            "m3": 1.5,
            "I2": 0.03,
            "I3": 0.02,
            "g0": 9.81,
        },
    },
    "3R-spatial": {
        "name": "Spatial anthropomorphic 3R robot",
        "description": "A base rotation (q1) about the vertical, then a planar 2R arm (q2, q3): DH alpha1 = pi/2",
        "joints": [
            {"type": "R", "alpha": "pi/2", "a": 0, "d": "l1", "theta": 0},
            {"type": "R", "alpha": 0, "a": "l2", "d": 0, "theta": 0},
            {"type": "R", "alpha": 0, "a": "l3", "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": [0, "dc1 - l1", 0], "inertia": {"yy": "I1"}},
            {"mass": "m2", "com": ["dc2 - l2", 0, 0], "inertia": {"xx": "I2x", "yy": "I2", "zz": "I2"}},
            {"mass": "m3", "com": ["dc3 - l3", 0, 0], "inertia": {"xx": "I3x", "yy": "I3", "zz": "I3"}},
        ],
        "gravity": [0, 0, "-g0"],
        "tool": [0, 0, 0],
        "parameters": {
            **{"l1": 0.4, "dc1": 0.2, "l2": 0.4, "dc2": 0.2, "l3": 0.3, "dc3": 0.15},
            **{"m1": 6, "m2": 4, "m3": 3, "I1": 0.05, "I2x": 0.004, "I2": 0.055, "I3x": 0.003, "I3": 0.023},
            "g0": 9.81,
        },
    },
    "RRP-polar": {
        "name": "Spatial polar (spherical) RRP robot",
        "description": "A base rotation (q1), an elevation joint (q2) and a prismatic reach along the arm (q3)",
        "joints": [
            {"type": "R", "alpha": "pi/2", "a": 0, "d": "l1", "theta": 0},
            {"type": "R", "alpha": "pi/2", "a": 0, "d": 0, "theta": "pi/2"},
            {"type": "P", "alpha": 0, "a": 0, "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": [0, "dc1 - l1", 0], "inertia": {"yy": "I1"}},
            {"mass": "m2", "com": [0, 0, 0], "inertia": {"xx": "I2", "yy": "I2", "zz": "I2z"}},
            {"mass": "m3", "com": [0, 0, "-dc3"], "inertia": {"xx": "I3", "yy": "I3", "zz": "I3z"}},
        ],
        "gravity": [0, 0, "-g0"],
        "tool": [0, 0, 0],
        "parameters": {
            **{"l1": 0.4, "dc1": 0.2, "dc3": 0.2, "m1": 6, "m2": 3, "m3": 2},
            **{"I1": 0.05, "I2": 0.02, "I2z": 0.01, "I3": 0.03, "I3z": 0.002, "g0": 9.81},
        },
    },
    "RPP-cylindrical": {
        "name": "Spatial cylindrical RPP robot",
        "description": "A base rotation (q1), a vertical lift (q2) and a horizontal radial reach (q3)",
        "joints": [
            {"type": "R", "alpha": 0, "a": 0, "d": "l1", "theta": 0},
            {"type": "P", "alpha": "-pi/2", "a": 0, "d": 0, "theta": 0},
            {"type": "P", "alpha": 0, "a": 0, "d": 0, "theta": 0},
        ],
        "links": [
            {"mass": "m1", "com": [0, 0, "dc1 - l1"], "inertia": {"zz": "I1"}},
            {"mass": "m2", "com": [0, 0, 0], "inertia": {"yy": "I2"}},
            {"mass": "m3", "com": [0, 0, "-dc3"], "inertia": {"yy": "I3"}},
        ],
        "gravity": [0, 0, "-g0"],
        "tool": [0, 0, 0],
        "parameters": {
            **{"l1": 0.3, "dc1": 0.15, "dc3": 0.2, "m1": 6, "m2": 3, "m3": 2},
            **{"I1": 0.05, "I2": 0.02, "I3": 0.03, "g0": 9.81},
        },
    },
}


# What a preset's routes say of each of its names, and the rules its values keep there beyond the
# description's own (app.robots.parameters): the exam's routes take its robot's eight numbers one by
# one, so each is bounded by itself, and M(q), singular at q2 = 0 unless I1 + I2 + m1 dc1^2 > 0
# (det M = m2 (I1 + I2 + m1 dc1^2 + m2 q2^2)), is refused at I1 with that reason.
PARAMETER_RULES: dict[str, dict] = {
    EXAM: {
        "meanings": {
            "l1": "distance between the two joint axes (DH a1, the base offset)",
            "l2": "distance from link 2's centre of mass to the end-effector",
            "dc1": "distance of link 1's centre of mass from joint 1",
            "m1": "mass of link 1",
            "m2": "mass of link 2",
            "I1": "inertia of link 1 about its centre of mass, axis normal to the plane",
            "I2": "inertia of link 2 about its centre of mass, axis normal to the plane",
            "g0": "gravity acceleration (0 on a horizontal plane)",
        },
        # name -> (strict?, lower bound)
        "bounds": {
            "l1": (True, 0.0),
            "l2": (False, 0.0),
            "dc1": (False, 0.0),
            "m1": (True, 0.0),
            "m2": (True, 0.0),
            "I1": (False, 0.0),
            "I2": (False, 0.0),
            "g0": (False, 0.0),
        },
        "positive": (
            {"field": "I1", "terms": ("I1", "I2", "m1 dc1^2"), "why": "otherwise M(q) is singular at q2 = 0"},
        ),
    },
}


def preset(name: str) -> dict:
    """A copy of one preset's description (callers may change it freely)."""
    return deepcopy(PRESETS[name])


def catalogue() -> dict[str, str]:
    """Preset name -> one-line description (GET /api/robots/presets)."""
    return {name: p["description"] for name, p in PRESETS.items()}
