"""Exercise 4: POST /api/ex4/control-torque (law (6) at a state) and /api/ex4/simulate (the closed loop)."""

from fastapi import APIRouter

from app.api import schemas
from app.api.convert import gains_from, robot_from, task_from, wall_from
from app.api.errors import blame, finite
from app.api.fastjson import FastJSONResponse, checked
from app.exercises import ex4
from app.workers import WorkerPool, shared_pool

# s; a maximum-size run with a wrong model (20001 samples) takes ~50 ms, a worker's first one ~0.5 s
# more (it compiles the loop); the limit is for gains so stiff that the integrator crawls
SIMULATION_TIME_LIMIT = 10.0


def compute_pool() -> WorkerPool:
    """The workers for simulations that need numerical integration (a wrong controller model)."""
    return shared_pool("simulation", size=2, queue=16, initializer="app.exercises.ex4:warm")


router = APIRouter(tags=["exercise 4"])


@router.post(
    "/api/ex4/control-torque", response_model=schemas.ControlTorqueOut, summary="Control law (6) at a state"
)
def ex4_control_torque(body: schemas.ControlTorqueIn) -> schemas.ControlTorqueOut:
    """Ex. 4: tau = M J^-1 (a - Jdot dq) + c + g - J^T F, with a from the target dynamics (2)-(3)."""
    robot, gains, task = robot_from(body.robot), gains_from(body.gains), task_from(body)
    with blame("q"):
        ex4.check_regular(robot, body.q)
    with blame():
        tau, a = ex4.control_torque(robot, gains, task, body.q, body.dq, body.F)
        state = ex4.end_effector_state(robot, body.q, body.dq)
    return schemas.ControlTorqueOut(
        tau=finite("tau", tau),
        acceleration_command=finite("acceleration_command", a),
        end_effector=finite("end_effector", state),
    )


@router.post(
    "/api/ex4/simulate",
    response_model=schemas.SimulateOut,
    summary="Closed loop against the wall",
    responses={
        503: {"description": "every simulation worker is busy and the queue is full; see Retry-After"}
    },
)
async def ex4_simulate(body: schemas.SimulateIn) -> FastJSONResponse:
    """Ex. 4: the plant (5) under law (6) against the wall, sampled every dt; the controller may use `belief`.

    With the exact model the motion is in closed form (milliseconds, answered here); with a wrong
    `belief` it is integrated in a bounded worker pool, so a crowd of them never stalls the server.
    """
    plant, gains, task, wall = (
        robot_from(body.robot),
        gains_from(body.gains),
        task_from(body),
        wall_from(body.wall),
    )
    belief = robot_from(body.belief, "belief") if body.belief is not None else None
    with blame("q0"):
        ex4.check_regular(belief or plant, body.q0)
    args = (plant, gains, task, wall, body.q0, body.dq0, body.duration, body.dt, belief)
    with blame():
        if belief is None or belief == plant:
            sim = ex4.simulate(*args)
        else:
            sim = await compute_pool().run(ex4.simulate, *args, time_limit=SIMULATION_TIME_LIMIT)
        eq = ex4.equilibrium(gains, task, wall)
    return FastJSONResponse(
        {
            "t": checked("t", sim.t),
            "q": checked("q", sim.q),
            "dq": checked("dq", sim.dq),
            "x": checked("x", sim.x),
            "y": checked("y", sim.y),
            "contact_force": checked("contact_force", sim.contact_force),
            "tau": checked("tau", sim.tau),
            "equilibrium": {
                "x": finite("x", eq.x),
                "y": finite("y", eq.y),
                "impedance_force": finite("impedance_force", eq.impedance_force),
                "wall_force": finite("wall_force", eq.wall_force),
            },
        }
    )
