"""Schemathesis over every route of the app's own /openapi.json: no 5xx, answers conform to the schema.

Every check runs on every route, positive_data_acceptance included: the schema states each rule JSON
Schema can say (joint counts per robot, n x n M with na <= n - 1 and len(c) = na, duration / dt in
bands, I1 + I2 + m1 dc1^2 > 0, each exercise's and robot's quantity names, parameter names, number
sizes; tests/api/test_schema_rules.py checks each against the server), so a schema-valid request must be
accepted. A few rules no JSON Schema can state remain (an expression's grammar, a positive definite
M, a description's physics, comparisons between fields, properties of the computed motion, a
variant's names that depend on its seed); for those fields alone, `map_case` below gives a positive
case a value that keeps the rule, each with its reason. The server's 422 for each broken rule is
tested in tests/api/test_api.py, tests/robots/test_robots_api.py and tests/robots/test_robots_exercises*.py. Negative
cases are sent as generated.

Seeded so a failure reproduces; modest example counts keep it to a few minutes (valid robot requests
derive, integrate and judge for real).
"""

import copy
import json
import math
import re
import zlib
from types import SimpleNamespace

import pytest
import schemathesis
from hypothesis import HealthCheck, seed, settings
from schemathesis.config import SchemathesisConfig
from schemathesis.generation.feedback import FeedbackSources
from schemathesis.pytest._test_builder import build_operation_test
from schemathesis.python._constants.orchestrator import make_constants_value_source

from app import robots
from app.api.check_collision import CollisionCheckIn
from app.api.check_interaction import InteractionCheckIn
from app.api.check_tracking import TrackingCheckIn
from app.api.schemas import DEFAULT_GAINS, DEFAULT_ROBOT, DEFAULT_TASK
from app.check import gain_condition
from app.exercises import ex4
from app.main import create_app
from app.robots.redundancy.solve import ACCELERATION_SCHEMES
from app.settings import Settings
from app.variants import variant
from app.warmup import warm_up

# The schema states /api/check's quantities, which the exam's model gives: on a fresh machine (no disk
# cache) under load that derivation took over schemathesis' default 10 s, and loading failed.
SCHEMA_DEADLINE = 300.0  # s
SIMULATION = "/api/ex4/simulate"
ROBOT_ROUTES = "^/api/robots/"
# Schemathesis' examples phase walks every path through a body's nested schemas for examples to combine:
# /api/check's subjects share the robots', tasks' and laws' schemas, and the walk took ~60 s (of the
# operation's ~150) to find just the 8 examples its body declares at the top. There the phase is off and
# test_declared_examples_conform sends those examples through the same checks.
EXAMPLES_SENT_DIRECTLY = ("/api/check",)
CONFIG = {
    "operations": [
        {"include-path": path, "phases": {"examples": {"enabled": False}}} for path in EXAMPLES_SENT_DIRECTLY
    ]
}


@pytest.fixture(scope="module")
def api_schema():
    """The app's own schema and schemathesis' feedback for it, loaded when the first fuzz test runs.
    Through schemathesis' pytest plugin (`schema.parametrize()`), every operation's example and
    coverage cases were built while pytest collected: ~85 s on this machine, in every xdist worker
    and in every run that ran none of these tests. Here each operation's are built in its own test."""
    warm_up()  # the lifespan does not run under schemathesis' ASGI client: the model derived first
    loaded = schemathesis.openapi.from_asgi(
        "/openapi.json",
        create_app(Settings(lab=False)),
        config=SchemathesisConfig.from_dict(CONFIG),
        timeout=SCHEMA_DEADLINE,
    )
    loaded.hook(map_case)
    return loaded, FeedbackSources(constants_value_source=make_constants_value_source(loaded))


# ------------------------------------------------------------------ values for the rules no schema can say
# Coverage-phase cases pass through `map_case` only, so each value is chosen from the generated one
# (a stable hash picks among valid values): the same generated case always becomes the same request.


def pick(options: list, generated: object):
    """One of `options`, chosen by the generated value (stable across runs)."""
    return options[zlib.crc32(json.dumps(generated, sort_keys=True, default=str).encode()) % len(options)]


# Finite on any interval and in the checker's grammar: products, sums, sin, cos and powers of the variable.
MOTIONS = ["0", "1", "{x}", "2*{x} - 1", "{x}^2*(3 - 2*{x})", "sin(pi*{x})/2", "0.3 + cos({x})", "pi/4*{x}^3"]
ANSWERS = ["0", "1", "17/2", "2*pi", "sqrt(2) - 1", "sin(1)^2 + cos(1)^2", "3*(4 - 1)^2", "-5/7"]


# A repaired body's robot of 5 or 6 joints derives now (a planar 6R in 5-10 s, its steps printed in
# more under load, /api/check's table too), once per process: the deadline catches a hang, not that.
DERIVATION_DEADLINE = 120.0  # s


def planar_chain(n: int) -> dict:
    """A planar nR robot under gravity: masses > 0 and I_zz > 0 make M positive definite for any n."""
    rows = [{"type": "R", "alpha": 0, "a": f"l{i}", "d": 0, "theta": 0} for i in range(1, n + 1)]
    links = [
        {"mass": f"m{i}", "com": [f"dc{i} - l{i}", 0, 0], "inertia": {"zz": f"I{i}"}} for i in range(1, n + 1)
    ]
    values = {
        f"{k}{i}": v for i in range(1, n + 1) for k, v in (("l", 0.5), ("dc", 0.25), ("m", 2), ("I", 0.05))
    }
    gravity = [0, "-g0", 0]
    return {
        "name": f"planar {n}R",
        "joints": rows,
        "links": links,
        "gravity": gravity,
        "parameters": {**values, "g0": 9.81},
    }


def descriptions(n: int) -> list[dict]:
    """Valid descriptions with n joints: the presets' own (2 to 4 joints), else a planar chain."""
    presets = [robots.preset(name) for name in robots.PRESETS if len(robots.preset(name)["joints"]) == n]
    return presets or [planar_chain(n)]


robots.model(robots.robot(planar_chain(1)))  # derived here once, so no request waits for a worker to start


def parameter_names(robot) -> list[str]:
    return sorted((robots.preset(robot) if isinstance(robot, str) else robot)["parameters"])


def symmetric_positive_definite(M: list[list[float]]) -> list[list[float]]:
    """The generated M made symmetric and strictly diagonally dominant with diagonal >= 1 (Gershgorin)."""
    n = len(M)
    out = [
        [0.0 if i == j else max(-1e4, min(1e4, (M[i][j] + M[j][i]) / 2)) for j in range(n)] for i in range(n)
    ]
    for i in range(n):
        out[i][i] = 1.0 + min(abs(M[i][i]), 1e4) + sum(abs(v) for v in out[i])
    return out


def renamed(names: list[str], mapping: dict) -> dict:
    """`mapping`'s values under the given names, in order."""
    return dict(zip(names, mapping.values(), strict=False))


# ------------------------------------------------------------------ the rules, one repair each


def valid_robot(body: dict) -> dict:
    """A description must parse in the grammar, use only the names it gives values and make M positive
    definite: no JSON Schema says that of free text and numbers together, so a positive case's
    description is a valid one with the same number of joints (the schema ties the other fields to it).
    Its names then replace the generated ones in `values` and `constants`, an override of 0 made 0.1: zero
    masses and inertias together (I2 = I3 = dc2 = 0 on the PRR) leave M(q) singular, the route's own 422."""
    robot = body.get("robot")
    if isinstance(robot, dict):
        body["robot"] = copy.deepcopy(pick(descriptions(len(robot["joints"])), robot))
        names = parameter_names(body["robot"])
        if isinstance(body.get("values"), dict):
            body["values"] = {k: 0.1 if v == 0 else v for k, v in renamed(names, body["values"]).items()}
        if isinstance(body.get("constants"), dict):
            body["constants"] = {k: v for k, v in body["constants"].items() if k not in names}
    return body


def motion_in(variable: str):
    """q(t) or q(s): each expression must parse in the grammar and stay finite on the interval.

    A motion in t goes through its MOTIONS shape once over [0, T] (t/T in place of s): a motion that turns
    a joint hundreds of times makes the adaptive quadrature take seconds.
    """

    def repair(body: dict) -> dict:
        if body.get("q") is None:  # min-time's path given as a standard profile instead
            return body
        x = variable if variable == "s" else f"(t/{body['T']!r})"
        body["q"] = [pick(MOTIONS, text).format(x=x) for text in body["q"]]
        return body

    return repair


def answer(body: dict) -> dict:
    """An answer must parse in the checker's grammar (no regular expression states balanced brackets)."""
    body["answer"] = pick(ANSWERS, body["answer"])
    return body


def answer_subject(body: dict) -> dict:
    """A collision, interaction or tracking body: its vectors as long as the robot has joints and as each
    other, and only its kind's own gains (rules no JSON Schema states, each tested in tests/check/): the
    subject becomes its schema's first example, the quantity a number that example has."""
    for key, model, quantity in (
        ("collision", CollisionCheckIn, "r_inf1"),
        ("interaction", InteractionCheckIn, "f"),
        ("tracking", TrackingCheckIn, "omega_n1"),
    ):
        if isinstance(body.get(key), dict):
            body[key] = copy.deepcopy(model.model_config["json_schema_extra"]["examples"][0])
            body["quantity"] = quantity
    return body


def spd(body: dict) -> dict:
    """M symmetric positive definite: no JSON Schema compares entries with each other or states eigenvalues."""
    body["M"] = symmetric_positive_definite(body["M"])
    return body


def regular_and_finite(body: dict) -> dict:
    """q2 != -l2 compares two fields; and 1/Md (the target dynamics) and Fd/Kd (its rest point) overflow
    for Md or Kd below ~1e-300: the case keeps |q2 + l2| >= 1e-3 and Md, Kd >= 1e-6, all else as generated."""
    robot = body.get("robot") or {}
    q = "q" if "q" in body else "q0"
    if q in body and abs(body[q][1] + robot.get("l2", DEFAULT_ROBOT.l2)) < 1e-3:
        body[q] = [body[q][0], body[q][1] + 1.0]
    gains = body.get("gains")
    for name in ("Md", "Kd"):
        if isinstance(gains, dict) and name in gains:
            gains[name] = max(gains[name], 1e-6)
    return body


def from_rest_point(body: dict) -> dict:
    """Whether the closed loop reaches the singularity q2 = -l2 (or, with a wrong model, leaves 1e6) is a
    property of the motion, the very answer asked for: a positive case starts at rest at the rest point
    of (2)-(3), x = xE + Fd/Kd, y = yE, moved within 1e5 m and farther than l1 from the base, so the
    motion stays off the singularity; a belief is the plant with a 10 % heavier link 2."""
    body = regular_and_finite(body)
    robot = {**DEFAULT_ROBOT.as_dict(), **(body.get("robot") or {})}
    task = {name: body.get(name, getattr(DEFAULT_TASK, name)) for name in ("Fd", "xE", "yE")}
    gains = {**vars(DEFAULT_GAINS), **(body.get("gains") or {})}
    x = max(-1e5, min(1e5, task["xE"] + task["Fd"] / gains["Kd"]))
    y = max(-1e5, min(1e5, task["yE"])) + (1.0 if abs(task["yE"]) < 1e-3 else 0.0)
    body["xE"], body["yE"] = x - task["Fd"] / gains["Kd"], y
    robot["l1"] = min(robot["l1"], math.hypot(x, y) / 2)
    body["robot"] = robot
    body["q0"], body["dq0"] = list(ex4.inverse_kinematics(SimpleNamespace(**robot), x, y)), [0.0, 0.0]
    if isinstance(body.get("belief"), dict):
        body["belief"] = {**robot, "m2": robot["m2"] * 1.1}
    return body


def integrable(body: dict) -> dict:
    """Whether the closed loop can be integrated within its budget of evaluations (else 'too stiff')
    depends on the gains, the inertia and the distance to go together: a positive case keeps KP <= 100,
    KD <= 20 and q_d, q0, dq0 within 3 of 0. And, a cost, not a rule: the run is cut to 1 s."""
    for name, limit in (("KP", 100.0), ("KD", 20.0)):
        body[name] = [min(v, limit) for v in body[name]]
    for name in ("q_d", "q0", "dq0"):
        if isinstance(body.get(name), list):
            body[name] = [max(-3.0, min(3.0, v)) for v in body[name]]
    body["duration"] = min(body.get("duration", 5.0), 1.0)
    return body


def reachable_bounds(body: dict) -> dict:
    """T* <= 1e4 s depends on the robot and the path: bounds of at least 1 N (m) keep it far below."""
    body["tau_max"] = [max(bound, 1.0) for bound in body["tau_max"]]
    return body


def without_closed_form(body: dict) -> dict:
    """Not a rule, a cost: sympy's closed form takes up to 5 s (tests/robots/test_robots_exercises.py checks it)."""
    body["closed_form"] = False
    return body


def redundancy_request(body: dict) -> dict:
    """Tasks and a scheme's parameters must fit the robot and each other (a component it can move, a link
    or joint it has, bounds in order, the parameters the scheme reads, a trajectory in the grammar): no
    JSON Schema compares those with the robot. A positive case moves joint 1, the scheme's parameters made
    valid, the rest as generated; a simulation is cut to 0.2 s at 100 Hz (a cost, not a rule). Whether
    J M^-1 W^-1 M^-1 J^T is invertible in floating point depends on q and the robot together (a
    prismatic joint 900 km out makes M^-1 vanish): a positive case keeps q within 3 of 0. Overrides are
    checked as the description's own (a physical inertia, M(q) positive definite), which no schema
    states: a positive case keeps the robot's values."""
    body["q"] = [max(-3.0, min(3.0, v)) for v in body["q"]]
    body["values"] = None
    n = len(body["q"])
    simulate = "T" in body
    task = {"task": "joint", "joint": 1}
    task |= {"trajectory": ["0.1*t"]} if simulate else {"velocity": [0.1], "acceleration": [0.1]}
    body["tasks"] = [task]
    if body.get("weights") != "inertia":
        body["weights"] = [1.0] * n
    body["damping"] = body.get("damping") if body.get("damping") is not None else 0.1
    body["threshold"] = max(body.get("threshold") or 1.0, 1e-3)
    body["limits"] = {"q_min": [-3.0] * n, "q_max": [3.0] * n, "dq_min": [-2.0] * n, "dq_max": [2.0] * n}
    body["limits"] |= {"ddq_min": [-5.0] * n, "ddq_max": [5.0] * n}
    body["obstacle"] = [5.0, 5.0, 5.0]
    body["basic"] = None
    if body.get("objective") is None and body.get("scheme") in ("null-space", "reduced-gradient"):
        body["objective"] = "joint-range"
    if simulate:
        body["T"], body["rate"] = min(body["T"], 0.2), 100.0
    return body


def collision_request(body: dict) -> dict:
    """A push's link, a fault's joint and their start must fit the robot and T, one of them at a time;
    a model override is the robot's own values' business (valid_robot renames only `values`); the
    budget depends on the gains and the inertia together. A positive case keeps the gains moderate
    and runs 0.3 s at 31 samples (a cost, not a rule)."""
    n = len(body["q0"])
    body["T"], body["samples"] = 0.3, 31
    body["model_values"] = None
    body["q0"] = [max(-3.0, min(3.0, v)) for v in body["q0"]]
    body["dq0"] = None
    body["K_O"] = [min(k, 50.0) for k in body.get("K_O") or [20.0] * n]
    body["k_E"] = min(body.get("k_E", 20.0), 50.0)
    controller = body.get("controller") or {}
    for name, limit in (("Kp", 100.0), ("Kd", 20.0)):
        if isinstance(controller.get(name), list):
            controller[name] = [min(v, limit) for v in controller[name]]
    for name in ("Kp", "Kd", "q_d", "amplitude"):  # a list ought to have n entries: the schema says so
        if isinstance(controller.get(name), list) and len(controller[name]) != n:
            controller[name] = None
    if controller.get("law", "pd-gravity") == "pd-gravity":
        controller["amplitude"] = None
    controller["frequency"] = min(controller.get("frequency", 1.0), 5.0)
    for name in ("q_d", "amplitude"):
        if isinstance(controller.get(name), list):
            controller[name] = [max(-1.0, min(1.0, v)) for v in controller[name]]
    body["controller"] = controller
    if isinstance(body.get("force"), dict):
        body["fault"] = None
        body["force"] |= {"link": min(body["force"]["link"], n), "t0": min(body["force"]["t0"], 0.1)}
    if isinstance(body.get("fault"), dict):
        body["fault"] |= {
            "joint": min(body["fault"]["joint"], n),
            "t0": min(body["fault"].get("t0", 0.0), 0.1),
        }
    return body


def control_request(body: dict) -> dict:
    """Gains symmetric positive definite of the law's sizes (the estimates' r is the robot's own, a
    Cartesian task square and reachable: the robot's kinematics decide), a reference and a disturbance
    in the grammar, a physical model, a loop that stays within its budget (a torque of 1e5 N m flings a
    robot of kilograms): no JSON Schema states these. A positive case gets diagonal gains of 10, the
    Cartesian law becomes computed torque, a model 10 % heavier, states and disturbances within 3 rad
    and 10 N m; a run is cut to 0.2 s."""
    n = len(body["q0"])
    controller = body["controller"]
    law = "computed-torque" if controller["law"] == "computed-torque-cartesian" else controller["law"]
    body["controller"] = {"law": law, "Kp": [10.0] * n, "Kd": [10.0] * n, "Lambda": [10.0] * n}
    regulation = law in ("pd-gravity", "pd-constant-gravity")
    body["reference"] = (
        {"q_d": [max(-3.0, min(3.0, v)) for v in (body["reference"].get("q_d") or [0.0] * n)]}
        if regulation
        else {"q": [pick(MOTIONS, i).format(x="t") for i in range(n)]}
    )
    body["q0"] = [max(-3.0, min(3.0, v)) for v in body["q0"]]
    if body.get("dq0") is not None:
        body["dq0"] = [max(-3.0, min(3.0, v)) for v in body["dq0"]]
    if body.get("disturbance") is not None:
        body["disturbance"] = [
            max(-10.0, min(10.0, v)) if isinstance(v, float | int) else "sin(t)" for v in body["disturbance"]
        ]
    robot = body["robot"]
    values = (robots.preset(robot) if isinstance(robot, str) else robot)["parameters"]
    body["values"] = None
    if body.get("model_values"):
        body["model_values"] = {k: 1.1 * values[k] for k in list(body["model_values"])[:1] if k in values}
    body["T"] = min(body["T"], 0.2)
    body["samples"] = min(body.get("samples", 301), 201)
    return body


def redundancy_check(body: dict) -> dict:
    """A redundancy problem to check is a valid redundancy request (its own repairs), and which quantities
    it has depends on its scheme's level: a positive case asks for dq1 (ddq1 at acceleration level)."""
    if isinstance(body.get("redundancy"), dict):
        problem = chain(valid_robot, redundancy_request)(body["redundancy"])
        problem.pop("T", None)
        problem.pop("rate", None)
        level = "ddq1" if problem.get("scheme") in ACCELERATION_SCHEMES else "dq1"
        body["redundancy"], body["quantity"] = problem, level
    return body


def gain_condition_check(body: dict) -> dict:
    """A gain condition to check: its robot a valid one at its own values, a sliding joint's range given (g
    may depend on its d), elastic joints' K far above these robots' alpha (K <= alpha leaves no Kp to
    meet the condition, a refusal no schema states) and a quantity the kind has for the robot's joints."""
    condition = body.get("condition")
    if isinstance(condition, dict):
        condition = valid_robot(condition)
        kinds = robots.robot(condition["robot"]).joint_types
        condition["values"] = None
        condition["ranges"] = [None if kind == "R" else [0.0, 1.0] for kind in kinds]
        condition["q_d"] = _clamped(condition.get("q_d"), -3.0, 3.0)
        if condition["kind"] == "elastic-joints-pd":
            condition["K"] = [1e6] * len(kinds)
        else:
            condition["K"], condition["gravity"] = None, True
        if condition["kind"] != "pd-iterative-gravity":
            condition["gamma"], condition["Kp"] = None, None
        elif isinstance(condition.get("Kp"), list):
            condition["Kp"] = [100.0] * len(kinds)
        if body["quantity"] not in gain_condition.quantities(condition["kind"], len(kinds)):
            body["quantity"] = "alpha"
        body["condition"] = condition
    return body


def interaction_request(body: dict) -> dict:
    """The robot square (as many tool components as joints) and regular at q0, each vector one entry per
    tool component, each gain matrix positive definite, a hybrid's start on its surface, a loop within
    its budget: no JSON Schema compares those with the robot and each other. A positive case takes the
    seed's RP robot at its values and the generated law with valid targets; the run is cut to 0.2 s."""
    body |= {"robot": "rp-2024-09-19", "values": None, "model_values": None, "q0": [0.1, 0.5], "dq0": None}
    body |= {"task": None}  # the square default: a task names components in the robot's plane
    body["T"], body["samples"] = min(body["T"], 0.2), min(body.get("samples", 201), 21)
    controller = body["controller"]
    controller["K_N"] = None  # one entry per joint, which no schema ties to the robot
    if controller["law"] == "hybrid":
        controller |= {"v_t": [0.1], "K_v": [5.0]}
        body["surface"] = {"normal": [0.0, 1.0]}
        return body
    controller |= {"M_d": [2.0, 2.0], "D_d": [60.0, 60.0], "K_d": [500.0, 500.0], "x_d": [0.65, -0.3]}
    controller |= (
        {"F_d": None, "KP": [400.0, 400.0], "KD": [40.0, 40.0]}
        if controller["law"] == "admittance"
        else {"F_d": None}
    )
    wall = body.get("environment") or {}
    body["environment"] = {
        "point": [0.6, 0.0],
        "normal": [-1.0, 0.0],
        "stiffness": min(wall.get("stiffness", 2000.0), 1e4),
        "damping": min(wall.get("damping", 0.0), 100.0),
    }
    return body


def _clamped(values, low: float, high: float):
    return [max(low, min(high, v)) for v in values] if isinstance(values, list) else values


def closed_regulation_loop(body: dict) -> dict:
    """A regulation or elastic loop within its budget depends on the gains, inertias and distances
    together, and a gain matrix's definiteness no schema states: a positive case has diagonal gains
    (Kp <= 100, Kd <= 20; K in [10, 1000], B >= 0.01), positions within 3 of 0 and a run of at most
    1 s (3 iterations); every range ordered, a sliding joint's given (g may depend on its d); the
    robot at its own values (overrides that leave M(q) singular somewhere are the description's
    refusal, which no schema states: I1 = 5.6e5 beside dc2 = 8.6e5 did)."""
    kinds = robots.robot(body["robot"]).joint_types
    body["values"] = None
    n = len(kinds)
    for name, limit in (("Kp", 100.0), ("Kd", 20.0)):
        body[name] = (
            [0.5 * limit] * n if isinstance(body[name][0], list) else _clamped(body[name], 1e-3, limit)
        )
    for name, low, high in (("K", 10.0, 1000.0), ("B", 0.01, 100.0)):
        if name in body:
            body[name] = _clamped(body[name], low, high)
    for name in ("q_d", "q0", "dq0", "theta0", "dtheta0"):
        body[name] = _clamped(body.get(name), -3.0, 3.0)
    body["T"] = min(body.get("T", 10.0), 1.0)
    if "law" in body:
        body["iterations"] = min(body.get("iterations", 6), 3)
    ranges = body.get("ranges") or [None] * n
    body["ranges"] = [
        [min(r), max(r) if max(r) > min(r) else min(r) + 1.0] if r else ([0.0, 1.0] if kind == "P" else None)
        for r, kind in zip(ranges, kinds, strict=True)
    ]
    if "K" not in body:
        body.pop("theta0", None), body.pop("dtheta0", None)
    return body


def stable_transmission(body: dict) -> dict:
    """The two masses within the loop's budget: masses >= 0.1 kg, K in [1, 1000] N/m, Kp <= 1000 N/m, dissipation <= 100
    N s/m, x0 within 3 of 0, a run of at most 2 s."""
    for name in ("B", "M"):
        body[name] = max(body[name], 0.1)
    body["K"] = max(1.0, min(body["K"], 1000.0))  # a soft spring puts theta_d metres away: a longer run
    body["Kp"] = min(body["Kp"], 1000.0)
    for name in ("D", "F_theta", "F_q"):
        if name in body:
            body[name] = min(body[name], 100.0)
    body["x0"] = _clamped(body.get("x0", [0.0] * 4), -3.0, 3.0)
    body["T"] = min(body.get("T", 20.0), 2.0)
    return body


def pendubot(body: dict) -> dict:
    """An underactuated robot with forced equilibria and a controllable linear model (whether g_u(q) = 0
    has a root, the rank and the basin of the linear design are the physics'): the 2R with joint 2
    unactuated at q_bar = (0.3, 1.2) rad (a push of -0.05 rad on both joints leaves that basin: a 422
    naming the perturbation); LQR weights in [0.01, 1000] and distinct poles in [-20, -0.5] 1/s kept; a
    push of 0 to 0.05 rad watched for at most 1 s."""
    out = {"robot": "2R", "unactuated": [2], "q_bar": [0.3, 1.2]}
    poles = body.get("poles") or []
    if (
        len(poles) == 4
        and all(-20 <= p <= -0.5 for p in poles)
        and all(b - a > 0.1 for a, b in zip(sorted(poles), sorted(poles)[1:], strict=False))
    ):
        out["poles"] = poles
    weights = [*(body.get("Q") or []), *(body.get("R") or [])]
    if (
        len(body.get("Q") or []) == 4
        and len(body.get("R") or []) == 1
        and all(1e-2 <= w <= 1e3 for w in weights)
    ):
        out |= {"Q": body["Q"], "R": body["R"]}
    out["perturbation"] = min(abs(body.get("perturbation", 0.05)), 0.05)
    out["T"] = min(body.get("T", 1.0), 1.0)
    out["samples"] = min(body.get("samples", 11), 51)
    return out


def chain(*repairs):
    def repair(body: dict) -> dict:
        for step in repairs:
            body = step(body)
        return body

    return repair


BODY_REPAIRS = {
    "/api/ex3/optimal-velocity/general": spd,
    "/api/ex4/control-torque": regular_and_finite,
    SIMULATION: from_rest_point,
    "/api/check": chain(valid_robot, redundancy_check, gain_condition_check, answer_subject, answer),
    "/api/robots/model": valid_robot,
    "/api/robots/share": valid_robot,
    "/api/robots/dynamics": valid_robot,
    "/api/robots/optimal-velocity": valid_robot,
    "/api/robots/equilibria": valid_robot,
    "/api/robots/pd-gravity": chain(valid_robot, integrable),
    "/api/robots/momentum-integral": chain(valid_robot, motion_in("t"), without_closed_form),
    "/api/robots/min-time": chain(valid_robot, motion_in("s"), reachable_bounds),
    "/api/robots/redundancy": chain(valid_robot, redundancy_request),
    "/api/robots/redundancy/simulate": chain(valid_robot, redundancy_request),
    "/api/robots/collision/simulate": chain(valid_robot, collision_request),
    "/api/robots/control/simulate": chain(valid_robot, control_request),
    "/api/robots/interaction/simulate": interaction_request,
    "/api/robots/control/regulation": chain(valid_robot, closed_regulation_loop),
    "/api/robots/control/elastic": chain(valid_robot, closed_regulation_loop),
    "/api/robots/control/elastic-transmission": chain(valid_robot, stable_transmission),
    "/api/robots/control/underactuated": pendubot,
}


def graded_names(case) -> dict:
    """A variant's quantity names depend on its seed, a path parameter no body schema can see."""
    v = variant(case.path_parameters["template"], int(float(case.path_parameters["seed"])))
    return {**case.body, "answers": renamed([q.name for q in v.questions], case.body["answers"])}


def seed_list(seeds: str) -> str:
    """At most 200 seeds: no regular expression counts the seeds of 'N-M' (the parameter's description
    states the rule)."""
    first = int(seeds.split(",")[0].split("-")[0][-4:])
    return f"{first},{first + 1}-{first + 3}"


def map_case(context, case):  # noqa: ARG001 - schemathesis's hook signature
    """In a positive case, replace only the fields whose rules no JSON Schema can state."""
    if case.meta is None or not case.meta.generation.mode.is_positive:
        return case
    if case.path in BODY_REPAIRS and isinstance(case.body, dict):
        case.body = BODY_REPAIRS[case.path](copy.deepcopy(case.body))
    elif case.path == "/api/variants/{template}/{seed}/grade" and isinstance(case.body, dict):
        case.body = graded_names(case)
    elif case.path.startswith("/api/export/") and isinstance((case.query or {}).get("seeds"), str):
        case.query = {**case.query, "seeds": seed_list(case.query["seeds"])}
    return case


def once_each(test):
    """The test, sent each distinct request once: the repairs above turn many coverage cases into the same
    body (/api/check: 3040 positive cases, 459 bodies), and a repeat is the answer cache's, tested in
    tests/api/test_answer_cache.py."""
    sent: set[str] = set()

    def test_once(case):
        request = [case.method, case.path, case.path_parameters, case.query, case.body]
        key = json.dumps(request, sort_keys=True, default=repr)
        if key not in sent:
            sent.add(key)
            test(case)

    return test_once


def fuzzed(api_schema, method: str, path: str, test, **hypothesis_settings) -> None:
    """Run schemathesis' test of one operation (its examples, fuzzing and coverage phases), as its
    pytest plugin builds it, seeded so a failure reproduces."""
    test = seed(20240919)(
        settings(deadline=None, suppress_health_check=list(HealthCheck), **hypothesis_settings)(
            once_each(test)
        )
    )
    schema, feedback = api_schema
    build_operation_test(
        config=schema.config,
        operation=schema[path][method],
        test_func=test,
        given_kwargs={},
        feedback=feedback,
    )()


def operations(keep) -> list:
    """(method, path) of each operation of the app's schema whose path `keep` accepts."""
    return [
        pytest.param(method.upper(), path, id=f"{method.upper()} {path}")
        for path, item in SPEC["paths"].items()
        if keep(path)
        for method in item
        if method in HTTP_METHODS
    ]


HTTP_METHODS = {"get", "put", "post", "delete", "options", "head", "patch", "trace"}
SPEC = create_app(Settings(lab=False)).openapi()  # ~1.5 s: the paths and methods, no case built


@pytest.mark.parametrize(
    ("method", "path"), operations(lambda p: p != SIMULATION and not re.match(ROBOT_ROUTES, p))
)
def test_every_route_conforms(api_schema, method, path):
    def conforms(case):
        case.call_and_validate(timeout=DERIVATION_DEADLINE)

    fuzzed(api_schema, method, path, conforms, max_examples=25)


@pytest.mark.parametrize("path", EXAMPLES_SENT_DIRECTLY)
def test_declared_examples_conform(api_schema, path):
    """The examples a body declares, for an operation whose examples phase is off (EXAMPLES_SENT_DIRECTLY)."""
    schema, _ = api_schema
    assert not schema.config.phases_for(operation=schema[path]["POST"]).examples.enabled
    body = SPEC["paths"][path]["post"]["requestBody"]["content"]["application/json"]["schema"]
    examples = SPEC["components"]["schemas"][body["$ref"].rsplit("/", 1)[1]]["examples"]
    assert len(examples) >= 8  # one per kind of subject the checker judges
    for example in examples:
        case = schema[path]["POST"].Case(body=example, media_type="application/json")
        case.call_and_validate(timeout=DERIVATION_DEADLINE)


# Each valid case of these derives, integrates or simulates a robot (up to seconds, not milliseconds):
# fewer examples keep the suite within its 10 minutes; the rules are each tested in test_schema_rules.
@pytest.mark.parametrize(("method", "path"), operations(lambda p: re.match(ROBOT_ROUTES, p)))
def test_every_robot_route_conforms(api_schema, method, path):
    def conforms(case):
        case.call_and_validate(timeout=DERIVATION_DEADLINE)

    fuzzed(api_schema, method, path, conforms, max_examples=6)


@pytest.mark.parametrize(("method", "path"), operations(lambda p: p == SIMULATION))
def test_simulation_route_conforms(api_schema, method, path):
    def conforms(case):
        # Each valid run is cut to at most 0.2 s of simulated time: validating thousands of samples
        # against the schema is what costs here, and long runs are checked in tests/api/test_api.py.
        # Invalid durations (> 20 s, not a number) are sent as generated.
        body = case.body
        if (
            isinstance(body, dict)
            and type(body.get("duration")) in (int, float)
            and 0 < body["duration"] <= 20
        ):
            body["duration"] = min(body["duration"], 0.2)
        case.call_and_validate()

    fuzzed(api_schema, method, path, conforms, max_examples=15)
