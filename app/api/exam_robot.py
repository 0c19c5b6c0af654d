"""GET /api/robot: the exam's RP robot, with the defaults, units and rules of every shared object."""

from dataclasses import asdict

from fastapi import APIRouter

from app.api import schemas
from app.exercises import ex4, ex5, rp
from app.exercises.trajectory import DEFAULT_TRAJECTORY
from app.exercises.trajectory import UNITS as TRAJECTORY_UNITS
from app.robots.exercises.optimal_velocity import MAX_JOINTS as GENERAL_MAX_JOINTS

router = APIRouter(tags=["robot"])


@router.get("/api/robot", response_model=schemas.RobotOut, summary="Default robot, units and limits")
def robot() -> schemas.RobotOut:
    """The default robot (the value of every omitted `robot` field), with units, meanings and rules."""
    rules = {
        name: f"{'>' if strict else '>='} {lower:g}, at most {schemas.LIMIT:g}"
        for name, (strict, lower) in rp.RULES.items()
    }
    return schemas.RobotOut(
        robot=rp.DEFAULT_ROBOT.as_dict(),
        units=rp.UNITS,
        meanings=rp.MEANINGS,
        rules=rules,
        trajectory=DEFAULT_TRAJECTORY.as_dict(),
        trajectory_units=TRAJECTORY_UNITS,
        gains=asdict(schemas.DEFAULT_GAINS),
        task=asdict(schemas.DEFAULT_TASK),
        wall=asdict(schemas.DEFAULT_WALL),
        ex4_units=ex4.UNITS,
        limits={
            "magnitude": schemas.LIMIT,
            "simulation_steps": schemas.MAX_STEPS,
            "simulation_duration": schemas.MAX_DURATION,
            "simulation_dt_min": schemas.MIN_DT,
            "simulation_dt_max": schemas.MAX_DT,
            "samples": ex5.MAX_SAMPLES,
            "joints": GENERAL_MAX_JOINTS,
        },
    )
