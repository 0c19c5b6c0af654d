"""Exercise 5: POST /api/ex5/inverse-dynamics and /api/ex5/min-time (horizontal plane, g0 = 0)."""

import math

import numpy as np
from fastapi import APIRouter
from starlette.concurrency import run_in_threadpool

from app.api import schemas
from app.api.convert import robot_from, robot_values, trajectory_from, trajectory_values
from app.api.errors import blame, finite
from app.api.fastjson import AnswerCache, BodyOnce, FastJSONResponse, checked, exact
from app.exercises import ex5
from app.exercises.rp import Robot
from app.exercises.trajectory import Trajectory

router = APIRouter(tags=["exercise 5"], route_class=BodyOnce)

# 32 answers of at most INLINE_SAMPLES samples (under 300 kB each) stay: 9 MB at most.
ANSWERS = AnswerCache(32)

# Up to this many samples tau(t) costs less than handing it to a thread (about a millisecond at
# 5000), so it is computed on the event loop; more would hold the loop, so those go to a thread.
INLINE_SAMPLES = 5_000


@router.post(
    "/api/ex5/inverse-dynamics",
    response_model=schemas.InverseDynamicsOut,
    summary="Inverse dynamics along trajectory (1)",
)
async def ex5_inverse_dynamics(body: schemas.InverseDynamicsIn) -> FastJSONResponse:
    """Ex. 5: tau(t) along trajectory (1) on a horizontal plane, at `samples` equally spaced times."""
    if body.samples <= INLINE_SAMPLES:
        return inverse_dynamics_answer(body)
    return await run_in_threadpool(inverse_dynamics_answer, body)


def inverse_dynamics_answer(body: schemas.InverseDynamicsIn) -> FastJSONResponse:
    """The JSON answer of POST /api/ex5/inverse-dynamics."""
    if body.samples > INLINE_SAMPLES:  # a rare large answer: not worth keeping
        return FastJSONResponse(inverse_dynamics_of(body))
    # Keyed on the request's numbers: a repeat skips building (and checking) its robot and trajectory.
    key = exact(body.samples, *robot_values(body.robot), *trajectory_values(body.trajectory))
    return ANSWERS.get(key, lambda: inverse_dynamics_of(body))


def inverse_dynamics_of(body: schemas.InverseDynamicsIn) -> dict:
    """The answer's numbers for the request's robot, trajectory and samples."""
    robot, traj = robot_from(body.robot), trajectory_from(body.trajectory)
    return inverse_dynamics(robot, traj, body.samples)


def inverse_dynamics(robot: Robot, traj: Trajectory, samples: int) -> dict:
    """tau(t) at `samples` times and the peak of |tau1|, checked finite (a 422 naming the result)."""
    with blame():
        t, tau1, tau2 = ex5.torque_columns(robot, traj, samples)
        peak = ex5.tau1_peak(robot, traj)
    # t lies in [0, T] for a finite T (the trajectory's own check): only the torques can overflow
    if not (np.isfinite(tau1).all() and np.isfinite(tau2).all()):
        checked("tau1", tau1)  # the 422 names the first that is not finite
        checked("tau2", tau2)
    return {
        "t": t,
        "tau1": tau1,
        "tau2": tau2,
        # a float's own test: errors.finite's array round trip cost more than the peak's formula
        "tau1_peak": peak if math.isfinite(peak) else finite("tau1_peak", peak),
    }


@router.post("/api/ex5/min-time", response_model=schemas.MinTimeOut, summary="Minimum motion time T*")
def ex5_min_time(body: schemas.MinTimeIn) -> schemas.MinTimeOut:
    """Ex. 5: the least T with |tau1(t)| <= tau_max1, and tau2 where tau1 saturates."""
    robot, shape = robot_from(body.robot), body.trajectory
    with blame():
        result = ex5.min_motion_time(robot, shape.a, shape.b, shape.k, body.tau_max1)
    return schemas.MinTimeOut(
        T_star=finite("T_star", result.T_star),
        saturation_times=finite("saturation_times", result.saturation_times),
        tau2_at_saturation=finite("tau2_at_saturation", result.tau2_at_saturation),
    )
