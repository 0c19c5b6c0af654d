"""Request models to the solvers' own parameter objects (which validate themselves once more)."""

from app.api import schemas
from app.api.errors import blame
from app.exercises import ex4
from app.robot import Robot
from app.trajectory import Trajectory


def robot_from(body: schemas.RobotIn, where: str = "robot") -> Robot:
    """The Robot of a request; a refused parameter is reported at body.<where>.<field>."""
    with blame(where):
        return Robot(**body.model_dump())


def trajectory_from(body: schemas.TrajectoryIn, where: str = "trajectory") -> Trajectory:
    """The trajectory (1) of a request."""
    with blame(where):
        return Trajectory(**body.model_dump())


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
