"""Fig. 1 and Fig. 2 of the exam, drawn as SVG from the same kinematics the solvers use.

Every point comes from the model's position functions (compiled once); this
module only maps metres to drawing units and places labels.
"""

import html
import math
import re
from dataclasses import dataclass
from functools import cache

import numpy as np

from app import model
from app.exercises import closed_form, ex2, ex4
from app.exercises.rp import DEFAULT_ROBOT, Robot
from app.exercises.trajectory import DEFAULT_TRAJECTORY, Trajectory
from app.model import RP

SCALE = 400.0  # drawing units per metre
MARGIN = 70.0
# The configuration of Fig. 1: link 1 raised, the slider half out.
FIG1_Q = (0.45, 0.35)

# What a label must keep clear of, as static/page.css draws it: stroke widths (drawing units) of the
# lines, the arrowheads (markers 7 stroke widths long and wide), and the type (22 units, subscripts
# 15 and lowered); a character is taken as 0.62 em wide, generously.
STROKE = {
    "axis": 2,
    "dim": 1.5,
    "extension": 1,
    "gravity": 3,
    "force": 3.5,
    "link": 14,
    "slider": 10,
    "guide": 26,
    "angle": 2,
    "wall-face": 4,
    "trail": 2.5,
}
MARKER = 7
TEXT, SUB, EM_PER_CHAR, SUB_DROP = 22.0, 15.0, 0.62, 6.6
CLEARANCE = 3.0
LABEL_SPACING = 9.0  # between two labels: closer, "g0 y0" reads as one word
DIMENSION_GAP = 20.0  # from a dimension line to its label's centre
# Where a label may go when its preferred place is taken: rings around its anchor (drawing units).
RINGS = (14, 20, 26, 34, 44, 56, 70)
DIRECTIONS = 24


@cache
def _points():
    """The model's position functions compiled once: link 1's CoM, joint 2, link 2's CoM, end-effector."""
    return {
        name: closed_form.compile_vector(closed_form.ARGS, fn(RP.q))
        for name, fn in (
            ("com1", model.link1_com),
            ("joint2", model.joint2_position),
            ("com2", model.link2_com),
            ("ee", model.end_effector),
        )
    }


@dataclass(frozen=True)
class Pose:
    """Where the parts of the robot are at one configuration (metres)."""

    q: tuple[float, float]
    base: np.ndarray
    com1: np.ndarray
    joint2: np.ndarray
    com2: np.ndarray
    ee: np.ndarray


def pose(robot: Robot, q) -> Pose:
    """Positions of the robot's parts at q, from app.model's kinematics."""
    args = (q[0], q[1], 0.0, 0.0, 0.0, 0.0, *robot.values())
    pts = {name: np.asarray(fn(*args), dtype=float).reshape(2) for name, fn in _points().items()}
    return Pose((float(q[0]), float(q[1])), np.zeros(2), **pts)


class Canvas:
    """An SVG drawing in metres, y up; converts to drawing units on output."""

    def __init__(self, ident: str):
        self.ident = ident
        self.items: list[str] = []
        self.extent: list[np.ndarray] = []
        self.obstacles: list[tuple[np.ndarray, np.ndarray, float]] = []  # segments (units) + half widths
        self.labels: list[tuple[bool, np.ndarray, str, float, float, str]] = []  # placed when drawn out

    def xy(self, p) -> tuple[float, float]:
        return float(p[0]) * SCALE, -float(p[1]) * SCALE

    def include(self, *points) -> None:
        self.extent.extend(np.asarray(p, dtype=float) for p in points)

    def line(self, p, r, cls: str, marker: bool = False) -> None:
        self.include(p, r)
        (x1, y1), (x2, y2) = self.xy(p), self.xy(r)
        end = f' marker-end="url(#{self.ident}-arrow)"' if marker else ""
        self.items.append(
            f'<line class="{cls}" x1="{x1:.1f}" y1="{y1:.1f}" x2="{x2:.1f}" y2="{y2:.1f}"{end}/>'
        )
        width = next((STROKE[k] for k in cls.split() if k in STROKE), 0.0)
        a, b = np.array([x1, y1]), np.array([x2, y2])
        if width:
            self.obstacles.append((a, b, width / 2))
        if marker and width and np.linalg.norm(b - a) > 0:
            self.obstacles.extend(arrowhead(a, b, MARKER * width))

    def polyline(self, points, cls: str) -> None:
        self.include(*points)
        coords = " ".join("{:.1f},{:.1f}".format(*self.xy(p)) for p in points)
        self.items.append(f'<polyline class="{cls}" points="{coords}"/>')
        width = STROKE.get(cls, 0.0)
        if width:
            xy = [np.array(self.xy(p)) for p in points]
            self.obstacles.extend((a, b, width / 2) for a, b in zip(xy, xy[1:], strict=False))

    def circle(self, p, radius: float, cls: str) -> None:
        x, y = self.xy(p)
        self.items.append(f'<circle class="{cls}" cx="{x:.1f}" cy="{y:.1f}" r="{radius:.1f}"/>')
        self.obstacles.append((np.array([x, y]), np.array([x, y]), radius + 1.5))

    def com(self, p) -> None:
        """The centre-of-mass symbol: a circle with two opposite filled quadrants."""
        x, y = self.xy(p)
        r = 9.0
        self.obstacles.append((np.array([x, y]), np.array([x, y]), r + 1.0))
        self.items.append(
            f'<g class="com"><circle cx="{x:.1f}" cy="{y:.1f}" r="{r}"/>'
            f'<path d="M{x:.1f},{y:.1f} h{r} a{r},{r} 0 0,0 {-r},{-r} z '
            f'M{x:.1f},{y:.1f} h{-r} a{r},{r} 0 0,0 {r},{r} z"/></g>'
        )

    def label(
        self, p, body: str, dx: float = 0.0, dy: float = 0.0, anchor: str = "middle", first: bool = False
    ) -> None:
        """A label at p, preferably offset by (dx, dy) drawing units; body is trusted SVG text markup.

        Placed when the figure is drawn out, once every line is known: at the preferred offset if that
        is clear of lines, arrowheads, joints and the labels placed before, else at the nearest clear
        place on rings around p. Labels `first` (a dimension's, whose place says what it measures)
        choose before the others.
        """
        self.labels.append((first, np.array(self.xy(p)), body, dx, dy, anchor))

    def obstacle(self, *points) -> None:
        """A drawn outline (points in drawing units) that labels keep clear of."""
        xy = [np.asarray(p, dtype=float) for p in points]
        self.obstacles.extend((a, b, 1.0) for a, b in zip(xy, xy[1:], strict=False))

    def _place_labels(self) -> None:
        placed: list[tuple[float, float, float, float]] = []
        for _first, at, body, dx, dy, anchor in sorted(self.labels, key=lambda item: not item[0]):
            size = text_size(body)
            spot = next(
                (o for o in label_offsets(dx, dy) if self._clear(box_at(at + o, size, anchor), placed)),
                np.array([dx, dy]),
            )
            x, y = at + spot
            placed.append(box_at(at + spot, size, anchor))
            self.include(np.array([x, -y]) / SCALE)
            self.items.append(
                f'<text x="{x:.1f}" y="{y:.1f}" text-anchor="{anchor}" dominant-baseline="middle">{body}</text>'
            )

    def _clear(self, box, placed) -> bool:
        if any(segment_box_distance(a, b, box) < half + CLEARANCE for a, b, half in self.obstacles):
            return False
        return not any(boxes_overlap(box, other, LABEL_SPACING) for other in placed)

    def arc(self, centre, radius_m: float, start: float, stop: float, cls: str) -> None:
        angles = np.linspace(start, stop, 24)
        points = [np.asarray(centre) + radius_m * np.array([math.cos(a), math.sin(a)]) for a in angles]
        self.polyline(points, cls)

    def dimension(self, p, r, offset_m: float, body: str, side: float = 1.0) -> None:
        """A dimension line parallel to p-r, offset to one side, with its label."""
        p, r = np.asarray(p, dtype=float), np.asarray(r, dtype=float)
        along = (r - p) / max(np.linalg.norm(r - p), 1e-9)
        normal = side * np.array([-along[1], along[0]])
        a, b = p + offset_m * normal, r + offset_m * normal
        self.line(p + 0.3 * offset_m * normal, a + 0.2 * offset_m * normal, "extension")
        self.line(r + 0.3 * offset_m * normal, b + 0.2 * offset_m * normal, "extension")
        self.line(a, b, "dim", marker=True)
        self.line(b, a, "dim", marker=True)
        self.label((a + b) / 2, body, *(np.array([normal[0], -normal[1]]) * DIMENSION_GAP), first=True)

    def svg(self, title: str, desc: str, css_class: str) -> str:
        self._place_labels()
        pts = np.array(self.extent) * np.array([SCALE, -SCALE])
        x0, y0 = pts.min(axis=0) - MARGIN
        x1, y1 = pts.max(axis=0) + MARGIN
        w, h = x1 - x0, y1 - y0
        return (
            f'<svg class="figure {css_class}" viewBox="{x0:.0f} {y0:.0f} {w:.0f} {h:.0f}" '
            f'role="img" aria-labelledby="{self.ident}-title {self.ident}-desc" '
            f'xmlns="http://www.w3.org/2000/svg">'
            f'<title id="{self.ident}-title">{html.escape(title)}</title>'
            f'<desc id="{self.ident}-desc">{html.escape(desc)}</desc>'
            f'<defs><marker id="{self.ident}-arrow" viewBox="0 0 10 10" refX="9" refY="5" '
            f'markerWidth="7" markerHeight="7" orient="auto-start-reverse">'
            f'<path d="M0,0 L10,5 L0,10 z" class="arrowhead"/></marker></defs>'
            + "".join(self.items)
            + "</svg>"
        )


# -- label placement: boxes estimated from the type, distances to the drawn segments (drawing units)
def text_size(body: str) -> tuple[float, float]:
    """(width, depth below the centre line) of a label's markup: its text and subscript characters."""
    subs = "".join(re.findall(r'<tspan class="sub"[^>]*>(.*?)</tspan>', body))
    text = html.unescape(re.sub(r"<[^>]+>", "", body))
    main = len(text) - len(html.unescape(subs))
    width = EM_PER_CHAR * (main * TEXT + len(html.unescape(subs)) * SUB)
    return width, (SUB_DROP + SUB / 2) if subs else TEXT / 2


def box_at(at, size: tuple[float, float], anchor: str) -> tuple[float, float, float, float]:
    """The box (x0, y0, x1, y1) of a label of `size` anchored at `at` (centred vertically)."""
    (x, y), (width, depth) = at, size
    x0 = {"start": x, "middle": x - width / 2, "end": x - width}[anchor]
    return x0, y - TEXT / 2, x0 + width, y + depth


def label_offsets(dx: float, dy: float):
    """The preferred offset, then rings around the anchor, nearest first, starting towards it."""
    yield np.array([dx, dy])
    start = math.atan2(dy, dx) if (dx or dy) else 0.0
    for radius in RINGS:
        for i in range(DIRECTIONS):
            k = (i + 1) // 2 * (1 if i % 2 else -1)  # 0, +1, -1, +2, -2, ...
            angle = start + 2 * math.pi * k / DIRECTIONS
            yield radius * np.array([math.cos(angle), math.sin(angle)])


def arrowhead(a: np.ndarray, b: np.ndarray, size: float) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """The three edges of the arrowhead at b of the line a-b (the marker's tip 0.1 size beyond b)."""
    along = (b - a) / np.linalg.norm(b - a)
    normal = np.array([-along[1], along[0]])
    tip = b + 0.1 * size * along
    back = tip - size * along
    left, right = back + size / 2 * normal, back - size / 2 * normal
    return [(tip, left, 0.5), (left, right, 0.5), (right, tip, 0.5)]


def boxes_overlap(p, q, margin: float) -> bool:
    return not (
        p[2] + margin <= q[0] or q[2] + margin <= p[0] or p[3] + margin <= q[1] or q[3] + margin <= p[1]
    )


def segment_box_distance(a: np.ndarray, b: np.ndarray, box) -> float:
    """0 if the segment a-b crosses the box, else the shortest distance between them."""
    # Plain floats, not 2-vectors: placing a page's labels asks this ~60 000 times, and numpy's
    # per-call overhead on two numbers made it seconds of the page's render.
    a, b = (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))
    x0, y0, x1, y1 = box
    if _crosses(a, b, box):
        return 0.0
    corners = ((x0, y0), (x1, y0), (x0, y1), (x1, y1))
    return min(_point_box(a, box), _point_box(b, box), *(_point_segment(c, a, b) for c in corners))


def _crosses(a: tuple[float, float], b: tuple[float, float], box) -> bool:
    """Liang-Barsky: does the segment a-b pass through the box?"""
    x0, y0, x1, y1 = box
    t0, t1, dx, dy = 0.0, 1.0, b[0] - a[0], b[1] - a[1]
    for p, q in ((-dx, a[0] - x0), (dx, x1 - a[0]), (-dy, a[1] - y0), (dy, y1 - a[1])):
        if p == 0:
            if q < 0:
                return False
            continue
        t = q / p
        if p < 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
    return t0 <= t1


def _point_box(p: tuple[float, float], box) -> float:
    x0, y0, x1, y1 = box
    return math.hypot(max(x0 - p[0], 0.0, p[0] - x1), max(y0 - p[1], 0.0, p[1] - y1))


def _point_segment(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    abx, aby = b[0] - a[0], b[1] - a[1]
    length2 = abx * abx + aby * aby
    t = 0.0 if length2 == 0 else min(max(((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / length2, 0.0), 1.0)
    dx, dy = p[0] - (a[0] + t * abx), p[1] - (a[1] + t * aby)
    return math.sqrt(dx * dx + dy * dy)


def sym(name: str, sub: str = "") -> str:
    """An italic symbol with an optional subscript, as SVG text."""
    if not sub:
        return f'<tspan class="sym">{name}</tspan>'
    return f'<tspan class="sym">{name}</tspan><tspan class="sub" baseline-shift="sub">{sub}</tspan>'


def _draw_robot(c: Canvas, p: Pose, ghost: bool = False) -> None:
    """Base, link 1 up to joint 2, the prismatic guide and link 2 out to the end-effector."""
    k = "ghost " if ghost else ""
    axis = (p.ee - p.joint2) / max(np.linalg.norm(p.ee - p.joint2), 1e-9)
    guide = 0.06
    c.line(p.base, p.joint2, k + "link")
    c.line(p.joint2 - guide * axis, p.joint2 + guide * axis, k + "guide")
    c.line(p.joint2, p.ee, k + "slider")
    if not ghost:
        c.circle(p.base, 10, "joint")
        c.com(p.com1)
        c.com(p.com2)
    c.circle(p.ee, 5 if not ghost else 4, k + "tip")


def _draw_base_and_axes(c: Canvas, length: float = 0.16) -> None:
    o = np.zeros(2)
    c.items.append(
        '<path class="ground" d="M-22,22 L22,22 M-22,22 l-8,10 M-8,22 l-8,10 M6,22 l-8,10 M20,22 l-8,10"/>'
    )
    c.items.append('<path class="pedestal" d="M0,0 L-14,22 L14,22 z"/>')
    c.obstacle((-30, 32), (-22, 22), (22, 22), (12, 32))
    c.obstacle((0, 0), (-14, 22), (14, 22), (0, 0))
    c.line(o, (length, 0.0), "axis", marker=True)
    c.line(o, (0.0, length), "axis", marker=True)
    c.label((length, 0.0), sym("x", "0"), 16, 12)
    c.label((0.0, length), sym("y", "0"), -18, -4)


def _draw_gravity(c: Canvas, at) -> None:
    at = np.asarray(at, dtype=float)
    c.line(at, at + (0.0, -0.16), "gravity", marker=True)
    c.label(at + (0.0, -0.08), sym("g", "0"), 16, 0, "start")


def _draw_gravity_normal(c: Canvas, at) -> None:
    """Gravity into the page (a horizontal plane of motion): the crossed-circle symbol."""
    at = np.asarray(at, dtype=float)
    x, y = c.xy(at)
    c.include(at + (0.05, 0.05), at - (0.05, 0.05))
    c.obstacles.append((np.array([x, y]), np.array([x, y]), 13.5))
    c.items.append(
        f'<g class="gravity-normal"><circle cx="{x:.1f}" cy="{y:.1f}" r="12"/>'
        f'<path d="M{x - 8:.1f},{y - 8:.1f} l16,16 M{x + 8:.1f},{y - 8:.1f} l-16,16"/></g>'
    )
    c.label(at, sym("g", "0"), 18, 0, "start")


def _robot_desc(robot: Robot, p: Pose) -> str:
    return (
        f"Drawn at q1 = {p.q[0]:.2f} rad and q2 = {p.q[1]:.2f} m, with l1 = {robot.l1:.2f} m, "
        f"dc1 = {robot.dc1:.2f} m and l2 = {robot.l2:.2f} m. Joint 1 (revolute) is at the origin; link 1 "
        f"reaches joint 2 at ({p.joint2[0]:.2f} m, {p.joint2[1]:.2f} m), its centre of mass at dc1 "
        "along it. The prismatic joint slides link 2 at right angles to link 1; q2 is the distance "
        f"from joint 2 to link 2's centre of mass at ({p.com2[0]:.2f} m, {p.com2[1]:.2f} m), and the "
        f"end-effector lies l2 further, at ({p.ee[0]:.2f} m, {p.ee[1]:.2f} m)."
    )


def figure1(
    robot: Robot = DEFAULT_ROBOT,
    q=FIG1_Q,
    ident: str = "fig1",
    gravity: bool = True,
    trajectory: Trajectory | None = None,
) -> str:
    """Fig. 1: the RP robot with q1, q2, l1, dc1, l2, the axes and gravity (optionally the motion (1))."""
    c = Canvas(ident)
    _draw_base_and_axes(c)
    notes = []
    if trajectory is not None:
        t = np.linspace(0.0, trajectory.T, 41)
        qs, _ = ex2.joint_trajectory(trajectory, t)
        trail = [pose(robot, qi).ee for qi in qs]
        c.polyline(trail, "trail")
        start, end = pose(robot, qs[0]), pose(robot, qs[-1])
        _draw_robot(c, end, ghost=True)
        q = qs[0]
        notes.append(
            f" The robot is drawn at the start of trajectory (1) (q1 = {start.q[0]:.2f} rad), the faint "
            f"one at its end (q1 = {end.q[0]:.2f} rad), with a = {trajectory.a:g} rad, "
            f"b = {trajectory.b:g} rad, k = {trajectory.k:g} m; the dotted curve is the end-effector's path."
        )
    p = pose(robot, q)
    _draw_robot(c, p)
    # q1: from the x0 axis to link 1.
    c.arc((0.0, 0.0), 0.2, 0.0, p.q[0], "angle")
    mid = 0.5 * p.q[0]
    c.label(0.2 * np.array([math.cos(mid), math.sin(mid)]), sym("q", "1"), 6, 0, "start")
    # Dimensions along link 1 (above it) and along link 2 (beside it).
    # l1 far enough out that d_c1's label fits between the two dimension lines.
    c.dimension(p.base, p.joint2, 0.17, sym("l", "1"), side=1.0)
    c.dimension(p.base, p.com1, 0.055, sym("d", "c1"), side=1.0)
    c.dimension(p.joint2, p.com2, 0.06, sym("q", "2"), side=1.0)
    c.dimension(p.com2, p.ee, 0.06, sym("l", "2"), side=1.0)
    if gravity:
        _draw_gravity(c, (-0.28, 0.25))
    else:
        _draw_gravity_normal(c, (-0.28, 0.2))
    title = "Fig. 1: the RP robot" + ("" if gravity else " on a horizontal plane")
    desc = _robot_desc(robot, p) + (
        " Gravity g0 points down, along minus y0."
        if gravity
        else " The plane is horizontal: gravity g0 points into the page, normal to the plane of motion."
    )
    return c.svg(title, desc + "".join(notes), "fig-robot")


def figure2(robot: Robot = DEFAULT_ROBOT, task: ex4.Task | None = None, ident: str = "fig2") -> str:
    """Fig. 2: the RP robot touching the compliant wall x = xE at the contact point (xE, yE)."""
    task = task or ex4.Task()
    q = ex4.inverse_kinematics(robot, task.xE, task.yE)
    p = pose(robot, q)
    c = Canvas(ident)
    _draw_base_and_axes(c)
    top, bottom = max(p.joint2[1], 0.2) + 0.1, min(p.ee[1], 0.0) - 0.2
    wall = [np.array([task.xE, bottom]), np.array([task.xE, top])]
    c.items.append(
        f'<rect class="wall" x="{task.xE * SCALE:.1f}" y="{-top * SCALE:.1f}" width="{0.08 * SCALE:.1f}" '
        f'height="{(top - bottom) * SCALE:.1f}"/>'
    )
    c.include(*wall, wall[1] + (0.08, 0.0))
    c.line(*wall, "wall-face")
    for yy in np.arange(bottom + 0.04, top, 0.06):
        c.line((task.xE, yy), (task.xE + 0.05, yy + 0.04), "hatch")
    _draw_robot(c, p)
    c.line(p.ee + (-0.17, 0.0), p.ee + (-0.02, 0.0), "force", marker=True)
    c.label(p.ee + (-0.1, 0.0), sym("F", "d"), 0, -14)
    c.label(p.ee, "(" + sym("x", "E") + ", " + sym("y", "E") + ")", -14, 22, "end")
    c.label((task.xE + 0.04, top), "compliant wall", 0, -14)
    _draw_gravity(c, (-0.18, 0.25))
    desc = (
        f"The robot of Fig. 1 touching a vertical compliant wall at x = xE = {task.xE:.2f} m; the "
        f"end-effector is at the contact point (xE, yE) = ({task.xE:.2f} m, {task.yE:.2f} m), reached "
        f"with q1 = {p.q[0]:.2f} rad and q2 = {p.q[1]:.2f} m. The desired force Fd = {task.Fd:g} N "
        "pushes horizontally into the wall. Gravity points down."
    )
    return c.svg("Fig. 2: the RP robot in contact with a compliant wall", desc, "fig-wall")


def exercise_figure(exercise: int) -> tuple[str, str]:
    """The SVG and the caption shown with each exercise."""
    if exercise == 1:
        return figure1(ident="fig1"), "Figure 1: an RP planar robot with an offset at the base."
    if exercise == 2:
        return (
            figure1(ident="fig1-ex2", trajectory=DEFAULT_TRAJECTORY),
            "Figure 1 with the motion of trajectory (1): q2 stays at k while q1 sweeps from a to a + 2b.",
        )
    if exercise == 3:
        return figure1(ident="fig1-ex3"), "Figure 1 again: the robot whose optimal velocity is asked for."
    if exercise == 4:
        return figure2(), "Figure 2: the RP robot in contact with a compliant wall."
    if exercise == 5:
        return (
            figure1(ident="fig1-ex5", gravity=False, trajectory=DEFAULT_TRAJECTORY),
            "Figure 1 on a horizontal plane, with the motion of trajectory (1).",
        )
    raise ValueError(f"no exercise {exercise}")


# The figures an exam may name (its `figure` key): each one's id on the page, in exercise order.
FIGURE_NAMES = ("fig1", "fig1-ex2", "fig1-ex3", "fig2", "fig1-ex5")


def named_figure(name: str) -> tuple[str, str]:
    """The SVG and caption of the figure an exam names."""
    return exercise_figure(FIGURE_NAMES.index(name) + 1)
