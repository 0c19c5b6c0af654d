"""Where a robot's parts are at one configuration: what its figures draw (numbers from the DH chain)."""

from dataclasses import dataclass

import numpy as np

from app.robots.description import Description
from app.robots.newton_euler import NewtonEuler


@dataclass(frozen=True)
class Skeleton:
    """Frame origins, joint axes, centres of mass and the tool at one q, in frame 0 [m]."""

    origins: np.ndarray  # (n + 1, 3): the origins of frames 0..n
    z_axes: np.ndarray  # (n + 1, 3): z_i, the axis joint i + 1 turns about or slides along
    coms: np.ndarray  # (n, 3): the links' centres of mass
    tool: np.ndarray  # (3,): the tool point


def skeleton(description: Description, q, values: dict[str, float] | None = None) -> Skeleton:
    """The robot's points at q from T_0^i (the description's values unless overridden)."""
    chain = NewtonEuler(description, values)
    q = np.asarray(q, dtype=float)
    frames = chain.frames(q)
    return Skeleton(
        origins=np.array([T[:3, 3] for T in frames]),
        z_axes=np.array([T[:3, 2] for T in frames]),
        coms=np.array([T[:3, :3] @ com + T[:3, 3] for T, com in zip(frames[1:], chain.com, strict=True)]),
        tool=chain.tool_position(q),
    )
