"""Any described robot in Viser, drawn from its own kinematics (the compiled frames T_0^i).

Every piece of a link is rigid in its DH frame, so each frame is one scene node ``/robot/f{i}``
posed at T_0^i (frame 0 coordinates) and per tick only those n poses change:

* link i (frame i): the common normal from (-a_i, 0, 0) to the origin, and for a revolute joint the
  offset d_i back along joint i's axis; for a prismatic joint, the sliding link along that axis;
* joint i+1's housing (frame i, axis z_i): a cylinder for a revolute joint, a guide spanning the
  slider's range for a prismatic one;
* link i's centre of mass as a dark marker; the tool point (frame n) with its trail in frame 0.

The whole robot hangs under ``/robot``, turned so that the description's gravity points down the
world's -z (Viser's up is +z); the gravity arrow is drawn along it. Sizes scale with the robot's
reach, so a 5 cm and a 5 m robot look alike and the camera frames either.
"""

import math

import numpy as np
import sympy as sp
import viser

from app.robots import Description
from app.robots.numeric import CompiledRobot

COLORS = {
    "base": (70, 70, 80),
    "links": [(40, 110, 200), (230, 140, 30), (60, 160, 90), (170, 70, 170), (200, 60, 60), (90, 90, 200)],
    "revolute": (55, 55, 65),
    "guide": (150, 150, 150),
    "com": (20, 20, 20),
    "tool": (200, 30, 30),
    "trail": (200, 30, 30),
    "gravity": (60, 60, 60),
}
EPS = 1e-9


def rotation_between(u, v) -> np.ndarray:
    """The smallest rotation taking unit vector u onto unit vector v (Rodrigues)."""
    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    axis, c = np.cross(u, v), float(np.dot(u, v))
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        if c > 0:
            return np.eye(3)
        # opposite: half a turn about any axis normal to u
        other = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        k = np.cross(u, other)
        k /= np.linalg.norm(k)
        return 2 * np.outer(k, k) - np.eye(3)
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


def wxyz(R: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of a rotation matrix."""
    return viser.transforms.SO3.from_matrix(np.asarray(R, dtype=float)).wxyz


def along(direction) -> np.ndarray:
    """Quaternion turning a node's local z axis (a cylinder's or a bar's axis) onto `direction`."""
    d = np.asarray(direction, dtype=float)
    return wxyz(rotation_between((0.0, 0.0, 1.0), d / max(np.linalg.norm(d), EPS)))


def world_rotation(gravity) -> np.ndarray:
    """The turn of frame 0 in the world that makes gravity point down (identity without gravity)."""
    g = np.asarray(gravity, dtype=float)
    size = float(np.linalg.norm(g))
    return np.eye(3) if size < EPS else rotation_between(g / size, (0.0, 0.0, -1.0))


class RobotDrawing:
    """One browser tab's robot: frames, links, joints, centres of mass, tool, trail, gravity."""

    def __init__(
        self,
        scene: viser.SceneApi,
        description: Description,
        robot: CompiledRobot,
        reach: float,
        ranges: list[tuple[float, float]],
    ):
        self.scene, self.d, self.f = scene, description, robot
        self.reach = max(float(reach), 0.05)
        self.ranges = ranges  # each joint's slider range: a prismatic guide spans it
        self.width = 0.045 * self.reach
        self.frames_visible = True
        self._sent: list = [None] * (self.d.n + 1)
        self.pose: np.ndarray | None = None  # the q it stands at: what a marker drawn for one q checks
        # The gravity vector's entries are description expressions: compiled once, never substituted.
        names = [description.symbols[k] for k in description.values]
        self._gravity_of = sp.lambdify(names, list(description.gravity), modules="numpy")
        scene.configure_default_lights(enabled=True, cast_shadow=False)
        gravity = self._gravity(description.values)
        self.turn = world_rotation(gravity)
        self.root = scene.add_frame("/robot", show_axes=False, wxyz=wxyz(self.turn))
        size = 3.0 * self.reach
        cell = 10 ** math.floor(math.log10(size / 10))
        scene.add_grid(
            "/grid", width=size, height=size, cell_size=cell, section_size=cell * 5, position=(0, 0, -1e-3)
        )
        self.nodes = [
            scene.add_frame(
                f"/robot/f{i}",
                axes_length=0.18 * self.reach,
                axes_radius=0.008 * self.reach,
                origin_radius=0.012 * self.reach,
            )
            for i in range(self.d.n + 1)
        ]
        self.trail = scene.add_line_segments(
            "/robot/trail", np.zeros((1, 2, 3)), COLORS["trail"], thickness=0.008 * self.reach
        )
        self.set_values(description.values)

    def _gravity(self, values: dict[str, float]) -> np.ndarray:
        """The gravity acceleration vector in frame 0 at these values (m/s²)."""
        return np.array(self._gravity_of(*(values[k] for k in self.d.values)), dtype=float)

    # -- geometry that is rigid in each frame (rebuilt when a parameter changes)
    def set_values(self, values: dict[str, float]) -> None:
        """Place every rigid piece for these parameter values (read off the frames at q = 0)."""
        self.values = dict(values)
        zero = np.zeros(self.d.n)
        T, coms, tool = self.f.frames(zero, values), self.f.coms(zero, values), self.f.tool(zero, values)
        w, kinds, n = self.width, self.d.joint_types, self.d.n
        add = self.scene
        add.add_box("/robot/f0/base", COLORS["base"], (3 * w, 3 * w, w), position=(0, 0, -w / 2))
        for i in range(1, n + 1):
            color = COLORS["links"][(i - 1) % len(COLORS["links"])]
            local = np.linalg.inv(T[i - 1]) @ T[i]  # A_i: frame i in frame i-1
            R, p = local[:3, :3], local[:3, 3]
            axis_in_i = R.T @ np.array([0.0, 0.0, 1.0])  # joint i's axis z_{i-1}, in frame i
            a = float((R.T @ p)[0])  # the common normal's length along x_i
            foot = np.array([-a, 0.0, 0.0])  # where the common normal meets joint i's axis
            name = f"/robot/f{i}"
            self._bar(f"{name}/normal", foot, np.zeros(3), w, color)
            if kinds[i - 1] == "R":
                self._bar(f"{name}/offset", foot - float(p[2]) * axis_in_i, foot, w, color)
            else:
                slide = 0.35 * self.reach
                self._box(f"{name}/slider", foot - slide * axis_in_i, foot, 0.7 * w, color)
            self._joint_housing(i, T, kinds[i - 1])
            com_local = T[i][:3, :3].T @ (coms[i - 1] - T[i][:3, 3])
            add.add_icosphere(f"{name}/com", 0.9 * w, COLORS["com"], position=tuple(com_local))
        tool_local = T[n][:3, :3].T @ (tool - T[n][:3, 3])
        self._bar(f"/robot/f{n}/tool_link", np.zeros(3), tool_local, 0.6 * w, COLORS["links"][(n - 1) % 6])
        add.add_icosphere(f"/robot/f{n}/tool", 0.8 * w, COLORS["tool"], position=tuple(tool_local))
        self._gravity_arrow(values)
        self._sent = [None] * (n + 1)
        self.pose = None

    def _joint_housing(self, i: int, T: np.ndarray, kind: str) -> None:
        """Joint i on the body before it (frame i-1, axis z_{i-1}): a cylinder, or a guide over its range."""
        w, parent = self.width, f"/robot/f{i - 1}"
        if kind == "R":
            self.scene.add_cylinder(
                f"{parent}/joint{i}", radius=1.2 * w, height=2.6 * w, color=COLORS["revolute"]
            )
            return
        # The guide: where frame i's origin can be along z_{i-1}, over the slider's range of q_i.
        d0 = float((np.linalg.inv(T[i - 1]) @ T[i])[2, 3])  # the offset d_i at q_i = 0
        lo, hi = self.ranges[i - 1]
        start, end = np.array([0.0, 0.0, d0 + lo]), np.array([0.0, 0.0, d0 + hi])
        self._box(f"{parent}/guide{i}", start, end, 1.3 * w, COLORS["guide"], opacity=0.55)

    def _bar(self, name: str, start, end, width: float, color, opacity: float | None = None) -> None:
        """A round bar from start to end (in its frame); nothing if they coincide."""
        start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
        length = float(np.linalg.norm(end - start))
        if length < EPS:
            self.scene.add_frame(name, show_axes=False)  # replaces a bar of earlier values
            return
        self.scene.add_cylinder(
            name,
            radius=width / 2,
            height=length,
            color=color,
            opacity=opacity,
            wxyz=along(end - start),
            position=tuple((start + end) / 2),
        )

    def _box(self, name: str, start, end, width: float, color, opacity: float | None = None) -> None:
        """A square bar from start to end (guides and sliding links)."""
        start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
        length = max(float(np.linalg.norm(end - start)), EPS)
        self.scene.add_box(
            name,
            color,
            (width, width, length),
            opacity=opacity,
            wxyz=along(end - start) if length > EPS else (1.0, 0.0, 0.0, 0.0),
            position=tuple((start + end) / 2),
        )

    def _gravity_arrow(self, values: dict[str, float]) -> None:
        """An arrow along gravity beside the robot, labelled with its size; hidden without gravity."""
        g = self._gravity(values)
        size = float(np.linalg.norm(g))
        direction = g / size if size > EPS else np.array([0.0, 0.0, -1.0])
        # Beside the reachable space (placed by frame_camera), else left of the base, up high.
        beside = getattr(self, "arrow_at", np.array([-0.9, 0.0, 0.5]) * self.reach)
        side = self.turn.T @ beside - 0.35 * self.reach * direction / 2
        tip = side + 0.35 * self.reach * direction
        self.scene.add_arrows(
            "/robot/gravity",
            np.array([[side, tip]]),
            COLORS["gravity"],
            shaft_radius=0.012 * self.reach,
            head_radius=0.035 * self.reach,
            head_length=0.08 * self.reach,
            visible=size > EPS,
        )
        self.scene.add_label(
            "/robot/gravity/label", f"g = {size:.3g} m/s²", position=tuple(side), visible=size > EPS
        )

    # -- per tick
    def set_pose(self, q) -> None:
        """Pose frames 1..n at T_0^i(q); a frame whose transform did not change is not resent."""
        self.pose = np.array(q, dtype=float)
        T = self.f.frames(self.pose, self.values)
        for i in range(1, self.d.n + 1):
            key = T[i].tobytes()
            if self._sent[i] == key:
                continue
            self._sent[i] = key
            self.nodes[i].wxyz = wxyz(T[i][:3, :3])
            self.nodes[i].position = T[i][:3, 3]

    def set_trail(self, points: np.ndarray) -> None:
        """The tool's path (N, 3) in frame 0 as a polyline."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(pts) < 2 or not np.all(np.isfinite(pts)):
            pts = np.zeros((2, 3))
        self.trail.points = np.stack([pts[:-1], pts[1:]], axis=1)

    def show_frames(self, visible: bool) -> None:
        """The joint frames' axes on or off (the links stay)."""
        self.frames_visible = visible
        for node in self.nodes:
            node.show_axes = visible

    def show_trail(self, visible: bool) -> None:
        self.trail.visible = visible

    def world_points(self, q: np.ndarray) -> np.ndarray:
        """Origins, centres of mass and tool points in world coordinates, for states q (N, n)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        pts = np.concatenate(
            [
                self.f.origins(q, self.values),
                self.f.coms(q, self.values),
                self.f.tool(q, self.values)[:, None, :],
            ],
            axis=1,
        ).reshape(-1, 3)
        return pts @ self.turn.T

    def frame_camera(self, client: viser.ClientHandle, q: np.ndarray, normal: int | None) -> None:
        """Point the camera so every point the robot can reach (sampled states q) is in view."""
        pts = self.world_points(q)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if not len(pts):
            pts = np.zeros((1, 3))
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        center = (lo + hi) / 2
        self.arrow_at = np.array([lo[0] - 0.15 * self.reach, center[1], center[2] + 0.25 * (hi[2] - lo[2])])
        self._gravity_arrow(self.values)
        radius = max(float(np.max(hi - lo)) / 2, 0.1 * self.reach, 0.05)
        if normal is not None:  # a planar robot: look at its plane, a little from above
            n_world = self.turn @ np.eye(3)[normal]
            if abs(n_world[2]) > 0.9:  # a horizontal plane: from above, tilted toward -y
                view = np.array([0.0, -0.55, 1.0])
            else:
                view = n_world + np.array([0.0, 0.0, 0.3])
        else:
            view = np.array([1.0, -1.4, 0.9])
        view /= np.linalg.norm(view)
        fov = float(getattr(client.camera, "fov", 0.8) or 0.8)  # vertical, rad
        width = float(getattr(client.camera, "image_width", 0) or 0)
        height = float(getattr(client.camera, "image_height", 0) or 0)
        aspect = width / height if width > 0 and height > 0 else 1.0
        # Measured in Chromium: the view is about a quarter narrower than fov and the size suggest.
        tan_v = 0.75 * math.tan(fov / 2)
        tan_h = tan_v * aspect
        if aspect < 0.8:
            # A phone held upright: the panel covers the lower half, so the robot goes in the upper half.
            distance = 1.1 * max(radius / tan_h, 2 * radius / tan_v)
            center = center - np.array([0.0, 0.0, 0.5 * distance * tan_v])
        else:
            distance = 1.1 * radius / min(tan_v, tan_h)
        client.camera.up_direction = (0.0, 0.0, 1.0)
        client.camera.position = tuple(center + distance * view)
        client.camera.look_at = tuple(center)
