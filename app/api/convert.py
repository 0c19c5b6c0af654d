"""Request models to the solvers' own parameter objects (which validate themselves once more)."""

from functools import lru_cache

from app.api import schemas
from app.api.errors import blame
from app.api.fastjson import exact
from app.exercises import ex4
from app.exercises.rp import Robot
from app.exercises.trajectory import Trajectory

ROBOT_FIELDS = tuple(schemas.RobotIn.model_fields)
TRAJECTORY_FIELDS = tuple(schemas.TrajectoryIn.model_fields)


def robot_values(body: schemas.RobotIn) -> tuple[float, ...]:
    """A request's robot parameters as numbers, in RobotIn's order (also an answer's key)."""
    return tuple(map(body.__getattribute__, ROBOT_FIELDS))


def trajectory_values(body: schemas.TrajectoryIn) -> tuple[float, ...]:
    """A request's trajectory (1) as numbers, in TrajectoryIn's order (also an answer's key)."""
    return tuple(map(body.__getattribute__, TRAJECTORY_FIELDS))


def robot_from(body: schemas.RobotIn, where: str = "robot") -> Robot:
    """The Robot of a request; a refused parameter is reported at body.<where>.<field>."""
    values = robot_values(body)
    with blame(where):
        return _robot(exact(*values), values)


def trajectory_from(body: schemas.TrajectoryIn, where: str = "trajectory") -> Trajectory:
    """The trajectory (1) of a request."""
    values = trajectory_values(body)
    with blame(where):
        return _trajectory(exact(*values), values)


# Robots and trajectories are frozen, and most requests name the same few: each is checked once
# (its checks cost as much as a request's numerics), then shared. A refused one raises, and is not kept.
@lru_cache(maxsize=1024)
# `key` is what lru_cache tells calls apart by: the values bit for bit (-0.0 is not 0.0).
def _robot(key: bytes, values: tuple[float, ...]) -> Robot:  # noqa: ARG001
    return Robot(**dict(zip(ROBOT_FIELDS, values, strict=True)))


@lru_cache(maxsize=1024)
def _trajectory(key: bytes, values: tuple[float, ...]) -> Trajectory:  # noqa: ARG001
    return Trajectory(**dict(zip(TRAJECTORY_FIELDS, values, strict=True)))


def gains_from(body: schemas.GainsIn) -> ex4.Gains:
    """The gains of Ex. 4."""
    with blame("gains"):
        return ex4.Gains(**body.model_dump())


def task_from(body: schemas.ControlTorqueIn | schemas.SimulateIn) -> ex4.Task:
    """Fd, xE, yE of Ex. 4 (top-level fields of the request)."""
    with blame():
        return ex4.Task(Fd=body.Fd, xE=body.xE, yE=body.yE)


def wall_from(body: schemas.WallIn) -> ex4.Wall:
    """The wall of Ex. 4."""
    with blame("wall"):
        return ex4.Wall(**body.model_dump())
