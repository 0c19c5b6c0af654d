"""Exercise 3: POST /api/ex3/optimal-velocity (the RP robot) and .../general (any M)."""

import numpy as np
from fastapi import APIRouter

from app.api import schemas
from app.api.convert import robot_from
from app.api.errors import blame, finite
from app.exercises import ex3, rp
from app.robots.exercises.optimal_velocity import (
    check_inertia,
    optimal_velocity_general,
    optimal_velocity_pseudoinverse,
)

router = APIRouter(tags=["exercise 3"])


@router.post(
    "/api/ex3/optimal-velocity",
    response_model=schemas.OptimalVelocityOut,
    summary="Optimal velocity of the RP robot",
)
def ex3_optimal_velocity(body: schemas.OptimalVelocityIn) -> schemas.OptimalVelocityOut:
    """Ex. 3: the joint velocity of least kinetic energy whose momentum of joint 1 is c."""
    robot = robot_from(body.robot)
    with blame():
        dq_star = ex3.optimal_velocity(robot, body.q, body.c)
        momentum = ex3.momentum(robot, body.q, dq_star)
        energy = rp.kinetic_energy(robot, body.q, dq_star)
    return schemas.OptimalVelocityOut(
        dq_star=finite("dq_star", dq_star),
        momentum=finite("momentum", momentum),
        kinetic_energy=finite("kinetic_energy", energy),
    )


@router.post(
    "/api/ex3/optimal-velocity/general",
    response_model=schemas.GeneralOptimalVelocityOut,
    summary="Optimal velocity for any n x n M",
)
def ex3_optimal_velocity_general(body: schemas.GeneralOptimalVelocityIn) -> schemas.GeneralOptimalVelocityOut:
    """Ex. 3 for any n: dq* = (Maa^-1 c, 0), and eq. (4) as a cross-check."""
    with blame("M"):
        check_inertia(body.M)
    # An ill-conditioned M may overflow; finite() below turns that into a 422 with its reason.
    with blame(), np.errstate(all="ignore"):
        dq_star = optimal_velocity_general(body.M, body.na, body.c)
        dq_pinv = optimal_velocity_pseudoinverse(body.M, body.na, body.c)
        energy = ex3.kinetic_energy(body.M, dq_star)
    return schemas.GeneralOptimalVelocityOut(
        dq_star=finite("dq_star", dq_star),
        dq_star_pseudoinverse=finite("dq_star_pseudoinverse", dq_pinv),
        kinetic_energy=finite("kinetic_energy", energy),
    )
