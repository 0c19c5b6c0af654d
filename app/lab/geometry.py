"""The RP robot in Viser: the exam's plane mapped into the 3D world, and the robot's scene nodes.

The exam works in a plane (x, y). All scene nodes live under one frame ``/plane`` whose
orientation is the ONLY place where the plane meets Viser's world (z up):

* vertical plane (Exercises 1-4, gravity along -y): plane (x, y) -> world (x, 0, y);
* horizontal plane (Exercise 5): plane (x, y) -> world (x, y, 0).

Inside ``/plane`` the robot follows the kinematics of ``app.model`` (Fig. 1): the revolute frame
``/plane/j1`` turns by q1 about the plane's normal, so link 1 lies along its local x axis (cos q1, sin q1)
with joint 2 at x = l1; the prismatic axis (sin q1, -cos q1) is the local -y axis, so the prismatic frame
``/plane/j1/j2`` sits at (l1, -q2) and carries link 2, whose centre of mass is its origin and whose
end-effector is l2 further along -y. Per tick only ``j1.wxyz`` and ``j2.position`` change.
"""

import math
from typing import Literal

import numpy as np
import viser

from app.exercises.rp import Robot

Plane = Literal["vertical", "horizontal"]

# Quaternions (w, x, y, z) of the plane frame in the world: a +90 deg turn about x lifts plane y to world z.
PLANE_WXYZ: dict[Plane, tuple[float, float, float, float]] = {
    "vertical": (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0),
    "horizontal": (1.0, 0.0, 0.0, 0.0),
}

# Where the camera starts for each plane (world coordinates): in front of a vertical plane, above a
# horizontal one.
CAMERA: dict[Plane, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "vertical": ((0.3, -1.75, 0.25), (0.3, 0.0, -0.12)),
    "horizontal": ((0.3, -1.1, 1.25), (0.3, -0.1, 0.0)),
}

COLORS = {
    "base": (70, 70, 80),
    "link1": (40, 110, 200),
    "link2": (230, 140, 30),
    "guide": (150, 150, 150),
    "com": (20, 20, 20),
    "ee": (200, 30, 30),
    "trail": (200, 30, 30),
    "gravity": (60, 60, 60),
    "wall": (120, 160, 120),
    "compression": (220, 60, 60),
    "contact": (20, 120, 20),
    "equilibrium": (130, 30, 160),
    "force": (200, 30, 30),
}

LINK_WIDTH = 0.035  # m, thickness of the drawn links (display only)
TAIL = 0.12  # m, how far link 2 is drawn behind its centre of mass (display only)


def plane_to_world(plane: Plane, point) -> np.ndarray:
    """A point (x, y) of the exam's plane in Viser's world coordinates."""
    x, y = float(point[0]), float(point[1])
    return np.array([x, 0.0, y]) if plane == "vertical" else np.array([x, y, 0.0])


def revolute_wxyz(q1: float) -> np.ndarray:
    """Quaternion of a rotation by q1 about the plane's normal (the local z axis)."""
    return np.array([math.cos(q1 / 2), 0.0, 0.0, math.sin(q1 / 2)])


def prismatic_position(robot: Robot, q2: float) -> np.ndarray:
    """Origin of link 2's frame in the revolute frame: joint 2 at (l1, 0), then q2 along -y."""
    return np.array([robot.l1, -q2, 0.0])


class RobotScene:
    """One browser tab's robot, plane, gravity arrow and end-effector trail."""

    def __init__(self, scene: viser.SceneApi, plane: Plane, robot: Robot):
        self.scene = scene
        self.robot = robot
        # Shadows double the cost of every frame; in software WebGL (a classroom PC without a GPU)
        # that is what made typing lag behind the animation.
        scene.configure_default_lights(enabled=True, cast_shadow=False)
        scene.configure_environment_map(None)  # image-based light: costly per pixel in software
        scene.add_light_hemisphere(
            "/sky", sky_color=(255, 255, 255), ground_color=(120, 120, 130), intensity=1.6
        )
        self.root = scene.add_frame("/plane", show_axes=False, wxyz=PLANE_WXYZ[plane])
        scene.add_grid("/plane/grid", width=2.0, height=2.0, cell_size=0.1, section_size=0.5)
        scene.add_frame("/plane/world", axes_length=0.15, axes_radius=0.006)
        scene.add_box("/plane/base", COLORS["base"], (0.08, 0.08, 0.08))
        self.gravity = scene.add_arrows(
            "/plane/gravity",
            np.array([[[-0.55, 0.45, 0.0], [-0.55, 0.15, 0.0]]]),
            COLORS["gravity"],
            shaft_radius=0.008,
            head_radius=0.025,
            head_length=0.06,
        )
        self.gravity_label = scene.add_label("/plane/gravity/label", "g0", position=(-0.52, 0.32, 0.0))
        self.trail = scene.add_line_segments(
            "/plane/trail", np.zeros((1, 2, 3)), COLORS["trail"], thickness=0.006
        )
        self.j1 = scene.add_frame("/plane/j1", axes_length=0.12, axes_radius=0.006)
        self.link1 = scene.add_box("/plane/j1/link1", COLORS["link1"], (1.0, LINK_WIDTH, LINK_WIDTH))
        self.com1 = scene.add_icosphere("/plane/j1/com1", 0.022, COLORS["com"])
        self.guide = scene.add_box("/plane/j1/guide", COLORS["guide"], (0.012, 2.0, 0.012), opacity=0.6)
        self.joint2 = scene.add_box("/plane/j1/joint2", COLORS["guide"], (0.05, 0.05, 0.05))
        self.j2 = scene.add_frame("/plane/j1/j2", axes_length=0.1, axes_radius=0.005)
        self.link2 = scene.add_box("/plane/j1/j2/link2", COLORS["link2"], (1.0, 1.0, 1.0))
        self.com2 = scene.add_icosphere("/plane/j1/j2/com2", 0.022, COLORS["com"])
        self.ee = scene.add_frame(
            "/plane/j1/j2/ee",
            axes_length=0.08,
            axes_radius=0.005,
            origin_radius=0.02,
            origin_color=COLORS["ee"],
        )
        self.set_plane(plane)
        self.set_robot(robot)

    def set_plane(self, plane: Plane) -> None:
        """Turn the whole scene into the vertical or horizontal plane; gravity only when vertical."""
        self.plane = plane
        self.root.wxyz = PLANE_WXYZ[plane]
        self.gravity.visible = plane == "vertical"
        self.gravity_label.visible = plane == "vertical"

    def set_robot(self, robot: Robot) -> None:
        """Place the fixed children (links, centres of mass, end-effector) for these proportions."""
        self.robot = robot
        self.link1.dimensions = (max(robot.l1, 1e-3), LINK_WIDTH, LINK_WIDTH)
        self.link1.position = (robot.l1 / 2, 0.0, 0.0)
        self.com1.position = (robot.dc1, 0.0, 0.0)
        self.guide.position = (robot.l1, 0.0, 0.0)
        self.joint2.position = (robot.l1, 0.0, 0.0)
        length = TAIL + robot.l2
        self.link2.dimensions = (LINK_WIDTH * 1.6, length, LINK_WIDTH * 1.6)
        self.link2.position = (0.0, (TAIL - robot.l2) / 2, 0.0)
        self.ee.position = (0.0, -robot.l2, 0.0)

    def set_pose(self, q) -> None:
        """The two joint transforms: rotation of the revolute frame, translation of the prismatic one."""
        q1, q2, l1 = float(q[0]), float(q[1]), self.robot.l1
        # A setter costs ~60 us even for an unchanged value, and most animations keep q2 fixed:
        # only send what changed since the last pose.
        sent = getattr(self, "_sent_pose", None)
        if sent is None or q1 != sent[0]:
            self.j1.wxyz = revolute_wxyz(q1)
        if sent is None or (q2, l1) != sent[1:]:
            self.j2.position = prismatic_position(self.robot, q2)
        self._sent_pose = (q1, q2, l1)

    def set_trail(self, points) -> None:
        """The end-effector path (N, 2) in the plane, drawn as a polyline."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(pts) < 2:
            pts = np.vstack([pts, pts]) if len(pts) else np.zeros((2, 2))
        xyz = np.column_stack([pts, np.zeros(len(pts))])
        self.trail.points = np.stack([xyz[:-1], xyz[1:]], axis=1)

    def end_effector_world(self) -> np.ndarray:
        """World position of the drawn end-effector, composed from the scene's own transforms."""
        T = viser.transforms
        chain = [
            T.SE3.from_rotation_and_translation(T.SO3(np.asarray(self.root.wxyz)), np.zeros(3)),
            T.SE3.from_rotation_and_translation(
                T.SO3(np.asarray(self.j1.wxyz)), np.asarray(self.j1.position)
            ),
            T.SE3.from_rotation_and_translation(T.SO3.identity(), np.asarray(self.j2.position)),
        ]
        pose = chain[0] @ chain[1] @ chain[2]
        return pose.apply(np.asarray(self.ee.position, dtype=float))


def set_camera(client: viser.ClientHandle, plane: Plane) -> None:
    """Frame the robot: from the front for a vertical plane, from above for a horizontal one."""
    position, look_at = CAMERA[plane]
    client.camera.up_direction = (0.0, 0.0, 1.0)
    client.camera.position = position
    client.camera.look_at = look_at
