"""Exercise 1: the symbolic model (GET /api/ex1/model) and its terms at a state (POST /api/ex1/dynamics)."""

from functools import cache

from fastapi import APIRouter

from app import model, printed
from app.api import schemas
from app.api.convert import robot_from, robot_values
from app.api.errors import blame
from app.api.fastjson import AnswerCache, FastJSONResponse, all_checked, exact
from app.exercises import ex1
from app.exercises.rp import DEFAULT_ROBOT
from app.steps import latex, text

router = APIRouter(tags=["exercise 1"])
ANSWERS = AnswerCache(1024)  # of about three hundred bytes each
TERMS = ("M", "c", "g", "tau", "Y", "coefficients")


def formula(symbol: str, expr) -> schemas.Formula:
    """A sympy result as LaTeX and as checker text."""
    return schemas.Formula(symbol=symbol, latex=latex(expr), text=text(expr))


def step_formula(key: str) -> schemas.Formula:
    """One step of the Lagrangian derivation as a Formula."""
    st = model.derivation().steps[key]
    return formula(st.symbol, st.expr)


@cache
def symbolic_model() -> schemas.ModelOut:
    """Built once: every step, the named results, minimality and the printed solution's errors."""
    a_bal, Y_bal = model.balanced_parametrization()
    minimality = ex1.minimality(DEFAULT_ROBOT)
    return schemas.ModelOut(
        steps=[schemas.StepOut(**st.as_dict()) for st in model.derivation().steps.values()],
        **{key: step_formula(key) for key in ("M", "c", "g", "C1", "C2", "Y", "a")},
        coefficients=step_formula("a"),
        r=minimality["r"],
        minimality=schemas.MinimalityOut(
            **minimality,
            balanced_a=formula(r"a_{\mathrm{bal}}", a_bal),
            balanced_Y=formula(r"Y_{\mathrm{bal}}", Y_bal),
        ),
        differences=[
            schemas.DifferenceOut(
                exercise=d.exercise,
                quantity=d.quantity,
                printed=formula(d.quantity, d.printed),
                derived=formula(d.quantity, d.derived),
                explanation=d.explanation,
            )
            for d in printed.differences()
        ],
        remarks=[schemas.RemarkOut(exercise=r.exercise, key=r.key, text=r.text) for r in printed.REMARKS],
    )


@router.get("/api/ex1/model", response_model=schemas.ModelOut, summary="Symbolic dynamic model, step by step")
def ex1_model() -> schemas.ModelOut:
    """Ex. 1: M, c, g, C1, C2, Y, a derived from the Lagrangian; is r = 3 minimal; printed-solution errors."""
    return symbolic_model()


@router.post("/api/ex1/dynamics", response_model=schemas.DynamicsOut, summary="M, c, g, tau, Y, a at a state")
async def ex1_dynamics(body: schemas.DynamicsIn) -> FastJSONResponse:
    """Ex. 1: M(q), c(q, dq), g(q), tau = M ddq + c + g = Y a at the state."""
    # Microseconds of compiled numerics, so on the event loop: a thread hop would cost more. The
    # answer goes out as orjson bytes (DynamicsOut is still its schema, checked by the API tests):
    # FastAPI's check of a returned model against the response model cost more than the physics.
    # A state asked again (the page's default, a class on the same exercise) is answered from the
    # bytes kept of its answer; q, dq and ddq are two numbers each (the schema), so the numbers in
    # a row tell the questions apart.
    key = exact(*robot_values(body.robot), *body.q, *body.dq, *body.ddq)
    return ANSWERS.get(key, lambda: dynamics(body))


def dynamics(body: schemas.DynamicsIn) -> dict:
    """M, c, g, tau, Y, a at the request's state, checked finite (a 422 naming the result)."""
    robot = robot_from(body.robot)
    with blame():
        d = ex1.dynamics(robot, body.q, body.dq, body.ddq)
    return all_checked({name: getattr(d, name) for name in TERMS})
