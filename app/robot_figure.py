"""Any robot drawn as SVG from its own kinematics (robots.skeleton), in the style of the exam's Fig. 1.

Planar robots are drawn in their plane of motion; spatial ones in an oblique view
with z0 up. Points come from the engine; this module only projects and draws.
"""

import math

import numpy as np

from app import robots
from app.figures import Canvas, sym
from app.robots.derivation import IN_PLANE, RobotModel

AXIS_NAMES = "xyz"
# The oblique view of spatial robots: seen from azimuth 35 degrees, 20 degrees above the horizon.
_AZ, _EL = math.radians(35), math.radians(20)
OBLIQUE = np.array(
    [
        [-math.sin(_AZ), math.cos(_AZ), 0.0],
        [-math.cos(_AZ) * math.sin(_EL), -math.sin(_AZ) * math.sin(_EL), math.cos(_EL)],
    ]
)


def drawing_pose(d: robots.Description, view: np.ndarray | None = None) -> np.ndarray:
    """The configuration figures show: revolute joints turned a little, prismatic ones half out.

    In an oblique view (2 x 3) a turned base can leave the arm edge-on, every link on one vertical line (the
    3R-spatial at q1 = 0.6 rad seen from azimuth 35 degrees); the base then turns to where the
    drawn links are longest.
    """
    q = np.array([(0.6 if i == 0 else 0.5) if t == "R" else 0.3 for i, t in enumerate(d.joint_types)])
    if view is None or d.joint_types[0] != "R":
        return q

    def drawn_length(q1: float) -> float:
        origins = robots.skeleton(d, np.r_[q1, q[1:]]).origins
        return float(np.linalg.norm(np.diff(origins, axis=0) @ view.T, axis=1).sum())

    q[0] = max((0.6, -0.6, 0.6 + math.pi / 2, -0.6 - math.pi / 2), key=drawn_length)
    return q


def projection(m: RobotModel | None) -> tuple[np.ndarray, tuple[str, str]]:
    """The 2 x 3 map from frame 0 to the drawing (a planar robot's plane, else oblique), and its axes."""
    if m is not None and m.planar:
        u, v = IN_PLANE[m.plane_normal]
        rows = np.zeros((2, 3))
        rows[0, u] = rows[1, v] = 1.0
        return rows, (AXIS_NAMES[u], AXIS_NAMES[v])
    return OBLIQUE, ("", "")


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.2f}" for x in p) + ") m"


def robot_figure(d: robots.Description, m: RobotModel | None, ident: str, q=None) -> str:
    """The robot at q (drawing_pose by default): links, joints, centres of mass, tool, axes and gravity.

    m, the derived model, says whether the robot is planar; without it (too large to derive) the
    figure is the oblique view.
    """
    P, (xname, yname) = projection(m)
    q = drawing_pose(d, P if P is OBLIQUE else None) if q is None else np.asarray(q, dtype=float)
    sk = robots.skeleton(d, q)
    c = Canvas(ident)

    def at(p) -> np.ndarray:
        return P @ np.asarray(p, dtype=float)

    size = max(0.3, float(np.ptp(np.vstack([sk.origins, sk.coms, sk.tool]) @ P.T, axis=0).max()))
    axis_len = 0.25 * size
    # Frame 0: the pedestal and its axes (the plane's two, or all three in the oblique view).
    c.items.append('<path class="pedestal" d="M0,0 L-14,22 L14,22 z"/>')
    origin = np.zeros(2)
    shown_axes = [
        (k, AXIS_NAMES[k]) for k in range(3) if np.linalg.norm(P[:, k]) > 0.5 or m is None or not m.planar
    ]
    for k, name in shown_axes:
        tip = axis_len * P[:, k]
        c.line(origin, tip, "axis", marker=True)
        c.label(tip + 0.06 * size * P[:, k] / max(np.linalg.norm(P[:, k]), 1e-9), sym(name, "0"))

    # Links between successive frame origins, then out to the tool; a prismatic link as the slider.
    for i, kind in enumerate(d.joint_types):
        a, b = at(sk.origins[i]), at(sk.origins[i + 1])
        if kind == "P":
            axis = at(sk.z_axes[i])
            if np.linalg.norm(axis) > 1e-6:
                axis = axis / np.linalg.norm(axis)
                c.line(a - 0.04 * size * axis, a + 0.08 * size * axis, "guide")
        c.line(a, b, "slider" if kind == "P" else "link")
    c.line(at(sk.origins[-1]), at(sk.tool), "link")
    placed: list[np.ndarray] = []
    for i, kind in enumerate(d.joint_types):
        p = at(sk.origins[i])
        if kind == "R":
            c.circle(p, 10, "joint")
        # Joints at one point (a = d = 0 between them) get their labels stacked, not overprinted.
        stacked = sum(np.linalg.norm(p - other) < 0.02 * size for other in placed)
        placed.append(p)
        c.label(p, sym("q", str(i + 1)), -16, -16 - 24 * stacked, "end")
    for com in sk.coms:
        c.com(at(com))
    c.circle(at(sk.tool), 6, "tip")
    c.include(at(sk.tool))

    gravity = np.array([float(e.xreplace(d.numeric_values())) for e in d.gravity])
    corner = np.min(np.vstack([at(p) for p in (*sk.origins, *sk.coms, sk.tool)]), axis=0)
    top = np.max(np.vstack([at(p) for p in (*sk.origins, *sk.coms, sk.tool)]), axis=0)
    anchor = np.array([corner[0] - 0.15 * size, top[1]])
    g_note = "No gravity."
    if np.linalg.norm(gravity) > 0:
        shown = P @ gravity
        if np.linalg.norm(shown) > 0.2 * np.linalg.norm(gravity):
            arrow = 0.22 * size * shown / np.linalg.norm(shown)
            c.line(anchor, anchor + arrow, "gravity", marker=True)
            c.label(anchor + arrow / 2, sym("g"), 14, 0, "start")
            g_note = "Gravity is drawn as the green arrow."
        else:
            x, y = c.xy(anchor)
            c.include(anchor + 0.05, anchor - 0.05)
            c.items.append(
                f'<g class="gravity-normal"><circle cx="{x:.1f}" cy="{y:.1f}" r="12"/>'
                f'<path d="M{x - 8:.1f},{y - 8:.1f} l16,16 M{x + 8:.1f},{y - 8:.1f} l-16,16"/></g>'
            )
            g_note = "Gravity points into the page, normal to the plane of motion."
    view = (
        f"in its plane of motion ({xname}0 to the right, {yname}0 up)"
        if m is not None and m.planar
        else "in an oblique view with z0 up"
    )
    state = ", ".join(
        f"q{i + 1} = {v:.2f} {'rad' if t == 'R' else 'm'}"
        for i, (t, v) in enumerate(zip(d.joint_types, q, strict=True))
    )
    joints = "; ".join(
        f"joint {i + 1} ({'revolute' if t == 'R' else 'prismatic'}) at {_fmt(sk.origins[i])}"
        for i, t in enumerate(d.joint_types)
    )
    desc = (
        f"The {d.joint_types} robot drawn {view} at {state}: {joints}; the tool at {_fmt(sk.tool)}. {g_note}"
    )
    return c.svg(f"The {d.joint_types} robot: {d.name}", desc, "fig-robot")
