"""The JSON API (docs/api.md) through Starlette's TestClient: numbers checked, bad input refused.

Independent routes: the geometry of Fig. 1 coded here by hand and differentiated
numerically (kinetic energy, potential energy, end-effector), KKT systems for
the optimization of Ex. 3, and one route cross-checked by another.
"""

import math
import re

import numpy as np
import pytest
import sympy as sp
from fastapi.testclient import TestClient

from app import model, printed
from app.check.vocabulary import SYMBOLS as BY_NAME
from app.exercises import ex1, ex3, ex4, ex5, rp
from app.exercises.rp import DEFAULT_ROBOT, Robot
from app.exercises.trajectory import DEFAULT_TRAJECTORY
from app.main import create_app
from app.settings import Settings

RNG = np.random.default_rng(20240919)
ROBOT = {"l1": 0.7, "l2": 0.15, "dc1": 0.3, "m1": 4.0, "m2": 2.5, "I1": 0.2, "I2": 0.08, "g0": 9.81}


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app(Settings(lab=False)), raise_server_exceptions=False) as c:
        yield c


def post(client: TestClient, path: str, body: dict) -> dict:
    response = client.post(path, json=body)
    assert response.status_code == 200, response.text
    return response.json()


# ----------------------------------------------------------- independent mechanics of Fig. 1


def com_positions(r: dict, q) -> tuple[np.ndarray, np.ndarray]:
    """Centres of mass: link 1 at dc1 along the link, link 2 at q2 along the normal axis (s1, -c1)."""
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    return r["dc1"] * np.array([c1, s1]), r["l1"] * np.array([c1, s1]) + q[1] * np.array([s1, -c1])


def end_effector(r: dict, q) -> np.ndarray:
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    return r["l1"] * np.array([c1, s1]) + (q[1] + r["l2"]) * np.array([s1, -c1])


def velocity(f, q, dq, h=1e-6) -> np.ndarray:
    """d/dt f(q(t)) by a central difference along dq."""
    q, dq = np.asarray(q, float), np.asarray(dq, float)
    return (f(q + h * dq) - f(q - h * dq)) / (2 * h)


def kinetic_energy(r: dict, q, dq) -> float:
    v1 = velocity(lambda x: com_positions(r, x)[0], q, dq)
    v2 = velocity(lambda x: com_positions(r, x)[1], q, dq)
    return 0.5 * (r["m1"] * v1 @ v1 + r["m2"] * v2 @ v2 + (r["I1"] + r["I2"]) * dq[0] ** 2)


def inertia_by_polarization(r: dict, q) -> np.ndarray:
    """M_ij from the quadratic form T: M_ij = T(e_i + e_j) - T(e_i) - T(e_j)."""
    e = np.eye(2)
    T = [kinetic_energy(r, q, e[i]) for i in range(2)]
    return np.array(
        [
            [kinetic_energy(r, q, e[i] + e[j]) - T[i] - T[j] if i != j else 2 * T[i] for j in range(2)]
            for i in range(2)
        ]
    )


def gravity_by_gradient(r: dict, q, h=1e-6) -> np.ndarray:
    def U(x):
        p1, p2 = com_positions(r, x)
        return r["g0"] * (r["m1"] * p1[1] + r["m2"] * p2[1])

    return np.array([(U(q + h * e) - U(q - h * e)) / (2 * h) for e in np.eye(2)])


def coriolis_by_lagrange(r: dict, q, dq, h=1e-5) -> np.ndarray:
    """c = dM/dt dq - 1/2 [dq^T dM/dq_i dq]_i, with dM/dq_k by central differences."""
    q, dq = np.asarray(q, float), np.asarray(dq, float)
    dM = [
        (inertia_by_polarization(r, q + h * e) - inertia_by_polarization(r, q - h * e)) / (2 * h)
        for e in np.eye(2)
    ]
    Mdot = dq[0] * dM[0] + dq[1] * dM[1]
    return Mdot @ dq - 0.5 * np.array([dq @ dM[i] @ dq for i in range(2)])


def random_state() -> tuple[list[float], list[float], list[float]]:
    return RNG.uniform(-2, 2, 2).tolist(), RNG.uniform(-1.5, 1.5, 2).tolist(), RNG.uniform(-3, 3, 2).tolist()


# ----------------------------------------------------------- health, robot, docs, CORS


def test_health(client):
    assert client.get("/api/health").json() == {"status": "ok"}


def test_robot_serves_the_defaults_of_robot_class(client):
    body = client.get("/api/robot").json()
    assert body["robot"] == Robot().as_dict()
    assert set(body["units"]) == set(Robot().as_dict())
    assert body["units"]["I1"] == "kg m^2"
    assert body["trajectory"] == DEFAULT_TRAJECTORY.as_dict()
    assert body["limits"]["samples"] == ex5.MAX_SAMPLES


def test_docs_are_served_from_this_server(client):
    html = client.get("/docs").text
    refs = re.findall(r"""(?:src|href|url)\s*[=:]\s*['"]([^'"]+)['"]""", html)
    assert refs and all(ref.startswith(("/", "#")) for ref in refs), refs
    assert "http://" not in html and "https://" not in html
    assert client.get("/docs/assets/swagger-ui-bundle.js").status_code == 200
    assert client.get("/docs/assets/swagger-ui.css").status_code == 200
    assert "http" not in client.get("/redoc").text.split("<body>")[1]


@pytest.mark.slow  # every route's example, robot derivations and simulations among them: ~15 s
def test_openapi_has_an_example_for_every_request_body(client):
    schema = client.get("/openapi.json").json()
    components = schema["components"]["schemas"]
    bodies = set()
    for path, operations in schema["paths"].items():
        for op in operations.values():
            if "requestBody" in op:
                ref = op["requestBody"]["content"]["application/json"]["schema"]["$ref"].split("/")[-1]
                example = components[ref]["examples"][0]
                url = path
                for parameter in op.get("parameters", []):  # a path parameter's own example fills it in
                    if parameter["in"] == "path":
                        url = url.replace(f"{{{parameter['name']}}}", str(parameter["schema"]["examples"][0]))
                assert client.post(url, json=example).status_code == 200, (path, example)
                bodies.add(path)
    assert bodies >= {
        p
        for p in schema["paths"]
        if p.startswith(("/api/ex1/d", "/api/ex2", "/api/ex3", "/api/ex4", "/api/ex5"))
    }
    assert len(bodies) >= 8


def test_cors_off_by_default_and_on_for_given_origins(client):
    preflight = {"Origin": "http://notebook.test:8888", "Access-Control-Request-Method": "POST"}
    assert "access-control-allow-origin" not in client.options("/api/ex1/dynamics", headers=preflight).headers
    app = create_app(Settings(lab=False, cors_origins=("http://notebook.test:8888",)))
    with TestClient(app) as other:
        answer = other.options("/api/ex1/dynamics", headers=preflight)
        assert answer.headers["access-control-allow-origin"] == "http://notebook.test:8888"
        denied = other.options("/api/ex1/dynamics", headers={**preflight, "Origin": "http://evil.test"})
        assert "access-control-allow-origin" not in denied.headers


# ----------------------------------------------------------- Exercise 1


def test_model_returns_every_step_and_the_named_results(client):
    body = client.get("/api/ex1/model").json()
    steps = model.derivation().steps
    assert [s["key"] for s in body["steps"]] == list(steps)
    assert all(s["mathml"].startswith("<math") and s["latex"] and s["text"] for s in body["steps"])
    for key in ("M", "c", "g", "C1", "C2", "Y", "a"):
        # The text form parses back to the derivation's own expression.
        parsed = sp.Matrix(sp.sympify(body[key]["text"], locals=BY_NAME))
        assert (parsed - sp.Matrix(steps[key].expr)).applyfunc(sp.simplify) == sp.zeros(*parsed.shape), key
        assert body[key]["latex"]
    assert body["coefficients"] == body["a"]
    assert body["r"] == 3 == body["minimality"]["r"]
    expected = ex1.minimality(DEFAULT_ROBOT)
    assert {key: body["minimality"][key] for key in expected} == expected
    assert {d["quantity"] for d in body["differences"]} == {d.quantity for d in printed.differences()}
    assert [r["key"] for r in body["remarks"]] == [r.key for r in printed.REMARKS]


def test_model_M_text_evaluates_to_the_inertia_of_fig1(client):
    text = client.get("/api/ex1/model").json()["M"]["text"]
    q = [0.3, -0.4]
    values = {BY_NAME[k]: v for k, v in ROBOT.items()} | {BY_NAME["q1"]: q[0], BY_NAME["q2"]: q[1]}
    M = np.array(sp.Matrix(sp.sympify(text, locals=BY_NAME)).subs(values), dtype=float)
    assert np.allclose(M, inertia_by_polarization(ROBOT, q), atol=1e-6)


@pytest.mark.parametrize("trial", range(4))
# Four trials, each at a fresh random state.
def test_dynamics_matches_the_lagrangian_of_fig1(client, trial):  # noqa: ARG001
    q, dq, ddq = random_state()
    body = post(client, "/api/ex1/dynamics", {"robot": ROBOT, "q": q, "dq": dq, "ddq": ddq})
    M, c, g, tau = (np.array(body[k]) for k in ("M", "c", "g", "tau"))
    Y, a = np.array(body["Y"]), np.array(body["coefficients"])
    assert Y.shape == (2, 3) and a.shape == (3,)
    assert np.allclose(M, inertia_by_polarization(ROBOT, q), atol=1e-6)
    assert np.allclose(g, gravity_by_gradient(ROBOT, q), atol=1e-5)
    assert np.allclose(c, coriolis_by_lagrange(ROBOT, q, dq), atol=1e-4)
    assert np.allclose(tau, M @ ddq + c + g)
    assert np.allclose(tau, Y @ a)


def test_dynamics_robot_defaults_and_partial_robot(client):
    q, dq, ddq = random_state()
    full = post(client, "/api/ex1/dynamics", {"q": q, "dq": dq, "ddq": ddq})
    assert np.allclose(full["tau"], ex1.dynamics(DEFAULT_ROBOT, q, dq, ddq).tau)
    heavier = post(client, "/api/ex1/dynamics", {"robot": {"m2": 9.0}, "q": q, "dq": dq, "ddq": ddq})
    assert np.allclose(heavier["tau"], ex1.dynamics(DEFAULT_ROBOT.replace(m2=9.0), q, dq, ddq).tau)


# ----------------------------------------------------------- Exercise 2


def test_momentum_integral_matches_a_trapezoid_of_fig1_momentum(client):
    traj = {"a": -0.2, "b": 0.8, "k": 0.35, "T": 1.7}
    body = post(client, "/api/ex2/momentum-integral", {"robot": ROBOT, "trajectory": traj})
    t = np.linspace(0.0, traj["T"], 4001)
    w = math.pi / traj["T"]
    p = [
        inertia_by_polarization(ROBOT, [traj["a"] + traj["b"] * (1 - math.cos(w * ti)), traj["k"]])
        @ [traj["b"] * w * math.sin(w * ti), 0.0]
        for ti in t
    ]
    h = np.trapezoid(np.array(p), t, axis=0)
    assert np.allclose(body["h"], h, rtol=1e-5, atol=1e-6)
    assert np.allclose(body["h_quadrature"], h, rtol=1e-5, atol=1e-6)
    # The insight of Ex. 2: h depends on neither a nor T.
    moved = post(
        client, "/api/ex2/momentum-integral", {"robot": ROBOT, "trajectory": traj | {"a": 1.1, "T": 5.0}}
    )
    assert np.allclose(moved["h"], body["h"]) and set(body["independent_of"]) == {"a", "T"}


# ----------------------------------------------------------- Exercise 3


def kkt_optimum(M: np.ndarray, na: int, c) -> np.ndarray:
    """min 1/2 dq^T M dq subject to Ma dq = c, solved as its KKT linear system."""
    n = M.shape[0]
    Ma = M[:na, :]
    K = np.block([[M, Ma.T], [Ma, np.zeros((na, na))]])
    return np.linalg.solve(K, np.concatenate([np.zeros(n), c]))[:n]


def test_optimal_velocity_is_the_constrained_minimum(client):
    q, c = [0.7, 0.45], 1.3
    body = post(client, "/api/ex3/optimal-velocity", {"robot": ROBOT, "q": q, "c": c})
    M = inertia_by_polarization(ROBOT, q)
    assert np.allclose(body["dq_star"], kkt_optimum(M, 1, [c]), atol=1e-6)
    assert body["dq_star"][1] == 0.0
    assert np.allclose(body["momentum"], M @ body["dq_star"], atol=1e-6)
    assert body["momentum"][0] == pytest.approx(c)
    assert body["kinetic_energy"] == pytest.approx(kinetic_energy(ROBOT, q, body["dq_star"]), rel=1e-6)


def test_ex3_momentum_solver_is_the_gradient_of_kinetic_energy():
    """app.exercises.ex3.momentum (appended for the API) against dT/d(dq) by central differences."""
    robot, q, dq = Robot(**ROBOT), [0.2, 0.6], np.array([0.8, -0.3])
    h = 1e-2  # T is quadratic in dq: the central difference is exact up to rounding
    grad = [
        (kinetic_energy(ROBOT, q, dq + h * e) - kinetic_energy(ROBOT, q, dq - h * e)) / (2 * h)
        for e in np.eye(2)
    ]
    assert np.allclose(ex3.momentum(robot, q, dq), grad, atol=1e-6)


@pytest.mark.parametrize("n", [2, 4, 7])
def test_optimal_velocity_general_is_the_constrained_minimum(client, n):
    A = RNG.normal(size=(n, n))
    M = A @ A.T + n * np.eye(n)
    na = int(RNG.integers(1, n))
    c = RNG.uniform(-2, 2, na)
    body = post(client, "/api/ex3/optimal-velocity/general", {"M": M.tolist(), "na": na, "c": c.tolist()})
    expected = kkt_optimum(M, na, c)
    assert np.allclose(body["dq_star"], expected, atol=1e-9)
    assert np.allclose(body["dq_star_pseudoinverse"], expected, atol=1e-9)
    assert np.allclose(body["dq_star"][na:], 0.0)


# ----------------------------------------------------------- Exercise 4

GAINS = {"Md": 1.5, "Dd": 40.0, "Kd": 400.0, "KD": 25.0, "KP": 150.0}
TASK = {"Fd": 6.0, "xE": 0.75, "yE": -0.1}


def test_control_torque_produces_the_commanded_cartesian_acceleration(client):
    q, dq, F = [0.4, 0.25], [0.3, -0.2], [-3.0, 0.5]
    body = post(
        client, "/api/ex4/control-torque", {"robot": ROBOT, "gains": GAINS, **TASK, "q": q, "dq": dq, "F": F}
    )
    x, y = end_effector(ROBOT, q)
    dx, dy = velocity(lambda z: end_effector(ROBOT, z), q, dq)
    # Target dynamics (2)-(3) solved for the accelerations.
    ax = (TASK["Fd"] - GAINS["Dd"] * dx - GAINS["Kd"] * (x - TASK["xE"])) / GAINS["Md"]
    ay = -GAINS["KD"] * dy - GAINS["KP"] * (y - TASK["yE"])
    assert np.allclose(body["acceleration_command"], [ax, ay], atol=1e-6)
    # The plant (5) under this tau: ddq from the Ex. 1 route, then the end-effector acceleration.
    terms = post(client, "/api/ex1/dynamics", {"robot": ROBOT, "q": q, "dq": dq, "ddq": [0.0, 0.0]})
    h = 1e-6
    J = np.column_stack(
        [
            (end_effector(ROBOT, np.add(q, h * e)) - end_effector(ROBOT, np.subtract(q, h * e))) / (2 * h)
            for e in np.eye(2)
        ]
    )
    M, c, g = np.array(terms["M"]), np.array(terms["c"]), np.array(terms["g"])
    ddq = np.linalg.solve(M, np.array(body["tau"]) + J.T @ F - c - g)
    dt = 1e-5  # ddx = J ddq + Jdot dq, with Jdot dq from the velocity one short step ahead
    vel_ahead = velocity(lambda z: end_effector(ROBOT, z), np.add(q, dt * np.array(dq)), dq)
    Jdot_dq = (vel_ahead - np.array([dx, dy])) / dt
    assert np.allclose(J @ ddq + Jdot_dq, [ax, ay], atol=1e-3)


def test_simulation_settles_at_the_equilibrium_of_the_impedance(client):
    wall = {"stiffness": 3000.0, "damping": 10.0}
    body = {
        "robot": ROBOT,
        "gains": GAINS,
        **TASK,
        "wall": wall,
        "q0": [0.2, 0.4],
        "dq0": [0.0, 0.0],
        "duration": 3.0,
        "dt": 0.002,
    }
    sim = post(client, "/api/ex4/simulate", body)
    assert (
        len(sim["t"]) == 1501 and sim["t"][1] == pytest.approx(0.002) and sim["t"][-1] == pytest.approx(3.0)
    )
    assert (
        sim["q"][0] == pytest.approx([0.2, 0.4])
        and len(sim["tau"]) == len(sim["x"]) == len(sim["contact_force"]) == 1501
    )
    assert np.allclose([sim["x"][0], sim["y"][0]], end_effector(ROBOT, [0.2, 0.4]))
    x_eq = TASK["xE"] + TASK["Fd"] / GAINS["Kd"]
    assert sim["equilibrium"]["x"] == pytest.approx(x_eq) and sim["equilibrium"]["y"] == pytest.approx(
        TASK["yE"]
    )
    assert sim["equilibrium"]["impedance_force"] == pytest.approx(TASK["Fd"])
    assert sim["equilibrium"]["wall_force"] == pytest.approx(wall["stiffness"] * TASK["Fd"] / GAINS["Kd"])
    assert sim["x"][-1] == pytest.approx(x_eq, abs=1e-4) and sim["y"][-1] == pytest.approx(
        TASK["yE"], abs=1e-4
    )
    assert sim["contact_force"][-1] == pytest.approx(sim["equilibrium"]["wall_force"], rel=1e-2)
    assert min(sim["contact_force"]) >= 0.0


def test_simulation_with_a_wrong_belief_differs_from_the_matched_one(client):
    base = {"robot": ROBOT, "gains": GAINS, **TASK, "duration": 1.0, "dt": 0.002}
    matched = post(client, "/api/ex4/simulate", base)
    wrong = post(client, "/api/ex4/simulate", base | {"belief": ROBOT | {"m2": 4.0}})
    robot = Robot(**ROBOT)
    expected = ex4.simulate(
        robot,
        ex4.Gains(**GAINS),
        ex4.Task(**TASK),
        ex4.Wall(),
        [0.0, 0.3],
        [0.0, 0.0],
        1.0,
        0.002,
        belief=robot.replace(m2=4.0),
    )
    assert np.allclose(wrong["x"], expected.x) and np.allclose(wrong["tau"], expected.tau)
    assert not np.allclose(wrong["x"], matched["x"])


# ----------------------------------------------------------- Exercise 5


def test_inverse_dynamics_on_the_horizontal_plane(client):
    traj = {"a": 0.1, "b": 0.5, "k": 0.3, "T": 1.2}
    body = post(client, "/api/ex5/inverse-dynamics", {"robot": ROBOT, "trajectory": traj, "samples": 25})
    t = np.array(body["t"])
    assert len(t) == 25 and t[0] == 0.0 and t[-1] == pytest.approx(traj["T"])
    w = math.pi / traj["T"]
    flat = Robot(**ROBOT | {"g0": 0.0})  # Ex. 5: horizontal plane, whatever g0 is sent
    for i in (0, 7, 13, 24):
        q = [traj["a"] + traj["b"] * (1 - math.cos(w * t[i])), traj["k"]]
        dq = [traj["b"] * w * math.sin(w * t[i]), 0.0]
        ddq = [traj["b"] * w * w * math.cos(w * t[i]), 0.0]
        tau = rp.torque(flat, q, dq, ddq)
        assert [body["tau1"][i], body["tau2"][i]] == pytest.approx(tau.tolist(), abs=1e-9)
    assert body["tau1_peak"] == pytest.approx(max(abs(v) for v in body["tau1"]))


def test_min_time_saturates_tau1_exactly(client):
    shape, tau_max1 = {"a": 0.1, "b": 0.5, "k": 0.3}, 2.0
    best = post(client, "/api/ex5/min-time", {"robot": ROBOT, "trajectory": shape, "tau_max1": tau_max1})
    T = best["T_star"]
    assert best["saturation_times"] == pytest.approx([0.0, T])
    # Cross-check with the inverse-dynamics route at T = T*: |tau1| peaks at tau_max1 at t = 0 and T.
    run = post(
        client, "/api/ex5/inverse-dynamics", {"robot": ROBOT, "trajectory": shape | {"T": T}, "samples": 101}
    )
    assert max(abs(v) for v in run["tau1"]) == pytest.approx(tau_max1)
    assert [run["tau2"][0], run["tau2"][-1]] == pytest.approx(best["tau2_at_saturation"])
    slower = post(
        client, "/api/ex5/inverse-dynamics", {"robot": ROBOT, "trajectory": shape | {"T": 1.01 * T}}
    )
    assert max(abs(v) for v in slower["tau1"]) < tau_max1


# ----------------------------------------------------------- bad input: 422 naming the field

STATE = {"q": [0.1, 0.2], "dq": [0.0, 0.0], "ddq": [0.0, 0.0]}
BAD = [
    # (path, raw JSON body, expected loc, a word the message must contain)
    ("/api/ex1/dynamics", '{"dq": [0, 0], "ddq": [0, 0]}', ["body", "q"], "required"),
    ("/api/ex1/dynamics", '{"q": [0, "1"], "dq": [0, 0], "ddq": [0, 0]}', ["body", "q", 1], "number"),
    ("/api/ex1/dynamics", '{"q": [0, true], "dq": [0, 0], "ddq": [0, 0]}', ["body", "q", 1], "number"),
    ("/api/ex1/dynamics", '{"q": [0], "dq": [0, 0], "ddq": [0, 0]}', ["body", "q"], "at least 2"),
    (
        "/api/ex1/dynamics",
        '{"robot": {"l1": 0}, "q": [0, 0], "dq": [0, 0], "ddq": [0, 0]}',
        ["body", "robot", "l1"],
        "greater than 0",
    ),
    (
        "/api/ex1/dynamics",
        '{"robot": {"m1": -1}, "q": [0, 0], "dq": [0, 0], "ddq": [0, 0]}',
        ["body", "robot", "m1"],
        "greater than 0",
    ),
    (
        "/api/ex1/dynamics",
        '{"robot": {"M2": 1}, "q": [0, 0], "dq": [0, 0], "ddq": [0, 0]}',
        ["body", "robot", "M2"],
        "not permitted",
    ),
    (
        "/api/ex1/dynamics",
        '{"robot": {"m2": Infinity}, "q": [0, 0], "dq": [0, 0], "ddq": [0, 0]}',
        ["body", "robot", "m2"],
        "finite",
    ),
    ("/api/ex1/dynamics", '{"q": [NaN, 0], "dq": [0, 0], "ddq": [0, 0]}', ["body", "q", 0], "finite"),
    ("/api/ex1/dynamics", '{"q": [0, 0], "dq": [-Infinity, 0], "ddq": [0, 0]}', ["body", "dq", 0], "finite"),
    ("/api/ex1/dynamics", '{"q": [0, 0], "dq": [0, 0], "ddq": [1e400, 0]}', ["body", "ddq", 0], "finite"),
    (
        "/api/ex1/dynamics",
        '{"q": [0, 0], "dq": [0, 0], "ddq": [1e9, 0]}',
        ["body", "ddq", 0],
        "less than or equal",
    ),
    (
        "/api/ex2/momentum-integral",
        '{"trajectory": {"T": 0}}',
        ["body", "trajectory", "T"],
        "greater than or equal",
    ),
    ("/api/ex2/momentum-integral", '{"trajectory": {"b": NaN}}', ["body", "trajectory", "b"], "finite"),
    ("/api/ex3/optimal-velocity", '{"q": [0, 0], "c": 0}', ["body", "c"], "greater than 0"),
    ("/api/ex3/optimal-velocity", '{"q": [0, 0]}', ["body", "c"], "required"),
    (
        "/api/ex3/optimal-velocity/general",
        '{"M": [[1, 2], [2, 1]], "na": 1, "c": [1]}',
        ["body", "M"],
        "positive definite",
    ),
    (
        "/api/ex3/optimal-velocity/general",
        '{"M": [[1, 0.5], [0, 1]], "na": 1, "c": [1]}',
        ["body", "M"],
        "symmetric",
    ),
    (
        "/api/ex3/optimal-velocity/general",
        '{"M": [[1, 0, 0], [0, 1, 0]], "na": 1, "c": [1]}',
        ["body", "M"],
        "square",
    ),
    (
        "/api/ex3/optimal-velocity/general",
        '{"M": [[1, 0], [0, 1]], "na": 2, "c": [1, 1]}',
        ["body", "na"],
        "1..1",
    ),
    (
        "/api/ex3/optimal-velocity/general",
        '{"M": [[1, 0], [0, 1]], "na": 0, "c": [1]}',
        ["body", "na"],
        "greater than or equal",
    ),
    (
        "/api/ex3/optimal-velocity/general",
        '{"M": [[1, 0], [0, 1]], "na": 1, "c": [1, 2]}',
        ["body", "c"],
        "length",
    ),
    (
        "/api/ex3/optimal-velocity/general",
        '{"M": [[1, 0], [0, 1]], "na": 1, "c": [NaN]}',
        ["body", "c", 0],
        "finite",
    ),
    ("/api/ex4/control-torque", '{"q": [0, -0.2], "dq": [0, 0], "F": [0, 0]}', ["body", "q"], "singular"),
    (
        "/api/ex4/control-torque",
        '{"gains": {"Kd": 0}, "q": [0, 0.3], "dq": [0, 0], "F": [0, 0]}',
        ["body", "gains", "Kd"],
        "greater than 0",
    ),
    (
        "/api/ex4/control-torque",
        '{"Fd": -1, "q": [0, 0.3], "dq": [0, 0], "F": [0, 0]}',
        ["body", "Fd"],
        "greater than 0",
    ),
    ("/api/ex4/simulate", '{"q0": [0, -0.2]}', ["body", "q0"], "singular"),
    ("/api/ex4/simulate", '{"belief": {"l2": 0.5}, "q0": [0, -0.5]}', ["body", "q0"], "singular"),
    ("/api/ex4/simulate", '{"belief": {"l1": -1}}', ["body", "belief", "l1"], "greater than 0"),
    ("/api/ex4/simulate", '{"duration": 20, "dt": 0.0001}', ["body", "dt"], "at most"),
    ("/api/ex4/simulate", '{"duration": 1000}', ["body", "duration"], "less than or equal"),
    ("/api/ex4/simulate", '{"dt": 1e-9}', ["body", "dt"], "greater than or equal"),
    ("/api/ex4/simulate", '{"wall": {"damping": -1}}', ["body", "wall", "damping"], "greater than or equal"),
    ("/api/ex5/inverse-dynamics", '{"samples": 1000000000}', ["body", "samples"], "less than or equal"),
    ("/api/ex5/inverse-dynamics", '{"samples": 1}', ["body", "samples"], "greater than or equal"),
    ("/api/ex5/inverse-dynamics", '{"samples": 10.5}', ["body", "samples"], "integer"),
    ("/api/ex5/min-time", '{"tau_max1": 0}', ["body", "tau_max1"], "greater than 0"),
    (
        "/api/ex5/min-time",
        '{"tau_max1": 1, "trajectory": {"b": -1}}',
        ["body", "trajectory", "b"],
        "greater than 0",
    ),
    ("/api/ex5/min-time", '{"tau_max1": Infinity}', ["body", "tau_max1"], "finite"),
]


@pytest.mark.parametrize(("path", "raw", "loc", "word"), BAD, ids=[f"{p}:{r[:40]}" for p, r, _, _ in BAD])
def test_bad_input_is_a_422_naming_the_field(client, path, raw, loc, word):
    response = client.post(path, content=raw, headers={"content-type": "application/json"})
    assert response.status_code == 422, response.text
    detail = response.json()["detail"]
    assert isinstance(detail, list) and detail
    assert any(item["loc"] == loc and word.lower() in item["msg"].lower() for item in detail), detail


def test_invalid_json_and_wrong_shapes_are_422(client):
    for raw in ("not json", "[1, 2]", '"text"', "{", b"\xff\xfe{"):
        response = client.post("/api/ex1/dynamics", content=raw, headers={"content-type": "application/json"})
        assert response.status_code == 422 and response.json()["detail"][0]["loc"][0] == "body"


def test_overflowing_results_are_a_422_not_a_500(client):
    # The largest allowed inputs still give finite answers ...
    huge = dict.fromkeys(ROBOT, 1e6)
    body = {"robot": huge, "q": [1e6, 1e6], "dq": [1e6, 1e6], "ddq": [1e6, 1e6]}
    response = client.post("/api/ex1/dynamics", json=body)
    assert response.status_code == 200 and all(math.isfinite(v) for v in response.json()["tau"])
    # ... and a valid request whose answer overflows a float is refused with a reason.
    tiny = {"M": [[5e-324, 0.0], [0.0, 1.0]], "na": 1, "c": [1e6]}
    response = client.post("/api/ex3/optimal-velocity/general", json=tiny)
    assert response.status_code == 422 and "not a finite number" in response.json()["detail"][0]["msg"]


# The cross-field rules the schema states are the rules the server enforces (a client that reads
# /openapi.json is never refused a body the schema allows).
@pytest.mark.parametrize(
    ("body", "accepted"),
    [
        ({"duration": 2.0, "dt": 1e-4}, True),  # 20 000 samples, the band dt >= 1e-4 s, duration <= 2 s
        ({"duration": 3.0, "dt": 1.5e-4}, False),  # 20 000 samples too, but in no band
        ({"duration": 20.0, "dt": 1e-3}, True),
        ({"dt": 1.5e-4}, False),  # the default duration, 4 s, needs dt >= 2e-4 s
    ],
)
def test_simulation_step_bands_are_the_schema_s(client, body, accepted):
    response = client.post("/api/ex4/simulate", json=body)
    assert (response.status_code == 200) is accepted, response.text[:300]
    anyof = client.get("/openapi.json").json()["components"]["schemas"]["SimulateIn"]["anyOf"]
    full = {"duration": 4.0, "dt": 1e-3, **body}
    stated = any(
        full["dt"] >= band["properties"]["dt"]["minimum"]
        and full["duration"] <= band["properties"]["duration"]["maximum"]
        and all(name in body for name in band.get("required", []))
        for band in anyof
    )
    assert stated is accepted


def test_a_robot_without_inertia_at_joint_1_is_refused_as_the_schema_says(client):
    body = {"robot": {"I1": 0.0, "I2": 0.0, "dc1": 0.0}, "q": [0.1, 0.3], "dq": [0.0, 0.0], "ddq": [0.0, 0.0]}
    response = client.post("/api/ex1/dynamics", json=body)
    assert response.status_code == 422 and response.json()["detail"][0]["loc"][:2] == ["body", "robot"]
    schemas = client.get("/openapi.json").json()["components"]["schemas"]
    anyof = next(v for k, v in schemas.items() if k.endswith("RobotIn") and "I1" in v["properties"])["anyOf"]
    assert {name for branch in anyof for name in branch["properties"]} == {"I1", "I2", "dc1"}


def test_a_tiny_dc1_keeps_m_positive_definite_though_its_square_underflows(client):
    """I1 = I2 = 0 and dc1 = 5e-324: I1 + I2 + m1 dc1^2 > 0 in exact arithmetic, 0 in floats; the rule
    follows the mathematics, as the schema does (schemathesis found the disagreement)."""
    body = {"robot": {"dc1": 5e-324, "I2": 0.0, "I1": 0.0}, "samples": 2, "trajectory": {}}
    assert client.post("/api/ex5/inverse-dynamics", json=body).status_code == 200
    body["robot"]["dc1"] = 0.0
    refused = client.post("/api/ex5/inverse-dynamics", json=body)
    assert refused.status_code == 422 and refused.json()["detail"][0]["loc"] == ["body", "robot", "I1"]
