"""Exercise 2: POST /api/ex2/momentum-integral."""

from fastapi import APIRouter

from app.api import schemas
from app.api.convert import robot_from, robot_values, trajectory_from, trajectory_values
from app.api.errors import blame
from app.api.fastjson import AnswerCache, BodyOnce, FastJSONResponse, checked, exact
from app.exercises import ex2
from app.exercises.rp import Robot
from app.exercises.trajectory import Trajectory

router = APIRouter(tags=["exercise 2"], route_class=BodyOnce)
ANSWERS = AnswerCache(256)  # of about a hundred bytes each


@router.post(
    "/api/ex2/momentum-integral",
    response_model=schemas.MomentumIntegralOut,
    summary="Integral h of the generalized momentum",
)
async def ex2_momentum_integral(body: schemas.MomentumIntegralIn) -> FastJSONResponse:
    """Ex. 2: h = integral of the generalized momentum over [0, T], closed form and by quadrature."""
    # Tens of microseconds of numpy: on the event loop, as a thread hop would cost several times
    # the work; orjson bytes with MomentumIntegralOut as their schema, as in ex1_dynamics.
    # Keyed on the request's numbers: a repeat skips building (and checking) its robot and trajectory.
    key = exact(*robot_values(body.robot), *trajectory_values(body.trajectory))
    return ANSWERS.get(
        key, lambda: momentum_integral(robot_from(body.robot), trajectory_from(body.trajectory))
    )


def momentum_integral(robot: Robot, traj: Trajectory) -> dict:
    """h in closed form and by quadrature, checked finite (a 422 naming the result)."""
    with blame():
        h, h_quadrature = ex2.momentum_integral(robot, traj), ex2.momentum_quadrature(robot, traj)
    return {
        "h": checked("h", h),
        "h_quadrature": checked("h_quadrature", h_quadrature),
        "independent_of": ex2.independent_of(),
    }
