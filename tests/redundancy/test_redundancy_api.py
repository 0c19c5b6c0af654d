"""POST /api/robots/redundancy and /simulate: every scheme answered, checked by independent routes, and refused
with a 422 naming the field."""

import math

import numpy as np
import pytest
import sympy as sp

from app import robots
from app.robots.redundancy import symbolic
from app.robots.redundancy.kinematics import chain, point
from app.robots.redundancy.tasks import Task, evaluate

Q3 = [0.3, 0.5, -0.4]
XY = {"task": "position", "components": ["x", "y"], "velocity": [0.2, -0.1]}


def post(client, body, status=200, path="/api/robots/redundancy"):
    response = client.post(path, json=body)
    assert response.status_code == status, response.text
    return response.json()


def test_the_contract_example(client):
    out = post(
        client,
        {"robot": "3R", "values": {}, "q": Q3, "dq": [0, 0, 0], "tasks": [XY], "scheme": "pseudoinverse"},
    )
    J = np.array(out["J"])
    c = chain(robots.robot("3R"))
    h = 1e-6
    numeric = np.array(
        [(c.tool_position(Q3 + h * e) - c.tool_position(Q3 - h * e))[:2] / (2 * h) for e in np.eye(3)]
    ).T
    assert np.allclose(J, numeric, atol=1e-7)
    assert np.allclose(J @ out["dq"], XY["velocity"], atol=1e-12)
    assert np.allclose(out["task_error"], 0, atol=1e-12)
    assert np.allclose(out["dq"], np.linalg.lstsq(J, XY["velocity"], rcond=None)[0])
    assert out["rank"] == 2 and out["method"] == "numeric"


SPATIAL_TASKS = [
    {"task": "position", "components": ["x", "z"], "velocity": [0.1, 0.2]},
]
SCHEMES = [
    {"scheme": "pseudoinverse"},
    {"scheme": "weighted", "weights": [1, 2, 3]},
    {"scheme": "weighted", "weights": "inertia"},
    {"scheme": "damped", "damping": 0.1},
    {"scheme": "damped", "damping_max": 0.2, "threshold": 0.5},
    {"scheme": "null-space", "dq0": [0.1, -0.2, 0.3]},
    {"scheme": "null-space", "objective": "manipulability", "gain": 2},
    {
        "scheme": "null-space",
        "objective": "joint-range",
        "gain": 1,
        "limits": {"q_min": [-1, -1, -1], "q_max": [1, 1, 1]},
    },
    {"scheme": "null-space", "objective": "obstacle", "obstacle": [0.5, 0.3, 0], "gain": 1},
    {"scheme": "sns", "limits": {"dq_min": [-2, -1.1, -2], "dq_max": [2, 1.1, 2]}},
    {"scheme": "sns-optimal", "limits": {"dq_min": [-2, -1.1, -2], "dq_max": [2, 1.1, 2]}},
    {"scheme": "reduced-gradient", "objective": "manipulability"},
]


@pytest.mark.parametrize(
    "scheme", SCHEMES, ids=lambda s: s["scheme"] + "-" + str(s.get("objective", s.get("weights", "")))
)
def test_every_velocity_scheme_meets_a_feasible_task(client, scheme):
    out = post(client, {"robot": "3R", "q": Q3, "tasks": [XY], **scheme})
    J = np.array(out["J"])
    if scheme["scheme"] == "damped":  # not exact: min |J dq - dr|^2 + mu^2 |dq|^2, by lstsq
        mu = out["damping"]
        stacked = np.vstack([J, mu * np.eye(3)])
        assert np.allclose(out["dq"], np.linalg.lstsq(stacked, [*XY["velocity"], 0, 0, 0], rcond=None)[0])
    else:
        assert np.allclose(J @ out["dq"], XY["velocity"], atol=1e-9)
    if scheme["scheme"] in ("sns", "sns-optimal"):
        assert out["scale"] == 1.0 and abs(out["dq"][1]) <= 1.1 + 1e-12
        assert out["saturated"] == [2]  # the pseudoinverse would move joint 2 at -1.22 rad/s


def test_kinetic_energy_weighted_solution_minimizes_the_kinetic_energy(client):
    """W = M(q) from /api/robots/dynamics (an independent route) and a KKT solve."""
    out = post(client, {"robot": "3R", "q": Q3, "tasks": [XY], "scheme": "weighted", "weights": "inertia"})
    M = np.array(
        post(
            client, {"robot": "3R", "q": Q3, "dq": [0, 0, 0], "ddq": [0, 0, 0]}, path="/api/robots/dynamics"
        )["M"]
    )
    J = np.array(out["J"])
    A = np.block([[M, J.T], [J, np.zeros((2, 2))]])
    assert np.allclose(
        out["dq"], np.linalg.solve(A, np.concatenate([np.zeros(3), XY["velocity"]]))[:3], atol=1e-9
    )


def test_null_space_motion_increases_manipulability(client):
    body = {
        "robot": "4R",
        "q": [0.2, 0.3, 0.4, 0.5],
        "tasks": [{**XY, "velocity": [0, 0]}],
        "scheme": "null-space",
    }
    body |= {"objective": "manipulability", "gain": 1.0}
    out = post(client, body)
    eps = 1e-3
    moved = post(client, body | {"q": (np.array(body["q"]) + eps * np.array(out["dq"])).tolist()})
    assert np.linalg.norm(out["dq"]) > 1e-3
    assert moved["H"] > out["H"]
    assert np.allclose(np.array(out["J"]) @ out["dq"], 0, atol=1e-12)  # the tool stays still


def test_joint_range_null_space_motion_decreases_the_distance_from_mid_range(client):
    limits = {"q_min": [-1.0] * 4, "q_max": [1.0] * 4}
    body = {
        "robot": "4R",
        "q": [0.2, 0.9, -0.8, 0.5],
        "tasks": [{**XY, "velocity": [0, 0]}],
        "scheme": "null-space",
    }
    body |= {"objective": "joint-range", "gain": 1.0, "limits": limits}
    out = post(client, body)
    moved = post(client, body | {"q": (np.array(body["q"]) + 1e-3 * np.array(out["dq"])).tolist()})
    assert moved["H"] < out["H"]


def test_priority_schemes_and_an_elbow_task(client):
    tasks = [XY, {"task": "point", "link": 2, "offset": [0, 0, 0], "components": ["y"], "velocity": [0.05]}]
    for scheme in ("task-priority", "reverse-priority", "augmentation"):
        out = post(client, {"robot": "4R", "q": [0.2, 0.3, 0.4, 0.5], "tasks": tasks, "scheme": scheme})
        J = np.array(out["J"])
        assert np.allclose(J @ out["dq"], [0.2, -0.1, 0.05], atol=1e-9), scheme
    assert out["algorithmic_singularity"] is False


def test_acceleration_and_torque_levels(client):
    q, dq = [0.2, 0.3, 0.4], [0.5, -0.2, 0.1]
    task = {"task": "position", "components": ["x", "y"], "acceleration": [1.0, -0.5]}
    for weight in ("identity", "inverse-inertia", "inverse-inertia-squared"):
        out = post(
            client,
            {"robot": "3R", "q": q, "dq": dq, "tasks": [task], "scheme": "min-torque", "weight": weight},
        )
        # tau from the dynamics route at the answered ddq: the engine's M ddq + c + g
        dyn = post(client, {"robot": "3R", "q": q, "dq": dq, "ddq": out["ddq"]}, path="/api/robots/dynamics")
        assert np.allclose(dyn["tau"], out["tau"], atol=1e-9)
        assert np.allclose(np.array(out["J"]) @ out["ddq"] + out["dJdq"], task["acceleration"], atol=1e-9)
    out = post(
        client,
        {
            "robot": "3R",
            "q": q,
            "dq": dq,
            "tasks": [task],
            "scheme": "sns-acceleration",
            "limits": {"ddq_min": [-2, -2, -2], "ddq_max": [2, 2, 2]},
        },
    )
    assert all(abs(v) <= 2 + 1e-9 for v in out["ddq"])


def test_a_planar_6r_given_in_numbers_only(client):
    """Derived symbolically (in seconds), with no parameter names: its one-state functions' parameter
    group is empty."""
    six = {
        "name": "planar 6R",
        "joints": [{"type": "R", "alpha": 0, "a": 0.3, "d": 0, "theta": 0} for _ in range(6)],
        "links": [{"mass": 1.0, "com": [-0.15, 0, 0], "inertia": {"zz": 0.01}} for _ in range(6)],
    }
    q = [0.1, 0.2, 0.3, 0.2, 0.1, 0.4]
    out = post(client, {"robot": six, "q": q, "tasks": [XY], "scheme": "weighted", "weights": "inertia"})
    assert np.allclose(np.array(out["J"]) @ out["dq"], XY["velocity"], atol=1e-9)


def test_symbolic_jacobian_steps_agree_with_the_numeric_jacobian(client):
    d = robots.robot("3R-spatial")
    model = robots.model(d)
    c = chain(d)
    tasks = [
        Task("position", components=("x", "y", "z")),
        Task("orientation", components=("z",)),
        Task("point", components=("x",), link=2, offset=(0.1, 0.0, 0.2)),
    ]
    found = {s.key: s for s in symbolic.steps(model, tasks)}
    q, dq = np.array([0.3, -0.4, 0.7]), np.array([0.5, 0.2, -0.3])
    subs = {
        **d.numeric_values(),
        **dict(zip(model.q, q, strict=True)),
        **dict(zip(model.dq, dq, strict=True)),
    }
    for i, task in enumerate(tasks, start=1):
        state = evaluate(c, task, q, dq)
        J = np.array(found[f"J{i}"].expr.xreplace(subs).evalf(), dtype=float)
        dJ = np.array(found[f"dJ{i}"].expr.xreplace(subs).evalf(), dtype=float)
        assert np.allclose(J, state.J, atol=1e-12)
        assert np.allclose(dJ @ dq, state.dJdq, atol=1e-12)
    out = post(
        client,
        {
            "robot": "3R-spatial",
            "q": q.tolist(),
            "tasks": [{"task": "position", "components": ["x", "z"], "velocity": [0, 0.1]}],
            "scheme": "pseudoinverse",
            "steps": True,
        },
    )
    assert [s["key"] for s in out["steps"]] == ["J1", "dJ1"] and sp.Symbol  # latex and text, as M(q)'s
    assert all(s["latex"] and s["text"] for s in out["steps"])


def test_spatial_pointing_steps_are_its_parts_and_compose_its_jacobian():
    """The symbolic [J_v; J_w] and axes b_1, b_2 of the 3R-spatial at numbers: the chain's, and composed as
    J_r = (b_k x u)^T J_w - b_k^T (I - u u^T) J_v / rho they give the task's numeric Jacobian."""
    d = robots.robot("3R-spatial")
    model = robots.model(d)
    c = chain(d)
    q, dq = np.array([0.3, -0.4, 0.7]), np.array([0.5, 0.2, -0.3])
    target = c.tool_position(q) + [0.4, -0.3, 0.6]
    task = Task("pointing", target=tuple(target), axis="y")
    found = {s.key: s for s in symbolic.steps(model, [task])}
    subs = {
        **d.numeric_values(),
        **dict(zip(model.q, q, strict=True)),
        **dict(zip(model.dq, dq, strict=True)),
    }
    parts = np.array(found["J1"].expr.xreplace(subs).evalf(), dtype=float)
    dparts = np.array(found["dJ1"].expr.xreplace(subs).evalf(), dtype=float)
    B = np.array(found["B1"].expr.xreplace(subs).evalf(), dtype=float)
    pm = point(c, q, d.n, c.tool, dq)
    assert np.allclose(parts, np.vstack([pm.Jv, pm.Jw]), atol=1e-12)
    assert np.allclose(dparts, np.vstack([pm.dJv, pm.dJw]), atol=1e-12)
    assert np.allclose(B, c.frames(q)[-1, :3, [0, 2]].T, atol=1e-12)
    rho = np.linalg.norm(target - pm.p)
    u = (target - pm.p) / rho
    J_r = np.cross(B.T, u) @ parts[3:] - B.T @ (np.eye(3) - np.outer(u, u)) @ parts[:3] / rho
    assert np.allclose(J_r, evaluate(c, task, q).J, atol=1e-12)


@pytest.mark.parametrize(
    ("change", "loc", "words"),
    [
        (
            {"tasks": [{"task": "position", "components": ["z"], "velocity": [1]}]},
            ["body", "tasks", 0, "components"],
            "z",
        ),
        ({"tasks": [XY] * 4}, ["body", "tasks"], "beyond"),
        ({"tasks": [XY, {"task": "joint", "joint": 1, "velocity": [0]}, XY]}, ["body", "tasks"], "beyond"),
        ({"q": [0.1, 0.2]}, ["body", "q"], "3 entries"),
        (
            {"tasks": [{"task": "point", "link": 4, "components": ["x"], "velocity": [0]}]},
            ["body", "tasks", 0, "link"],
            "1..3",
        ),
        ({"tasks": [{**XY, "velocity": [1]}]}, ["body", "tasks", 0, "velocity"], "2 entries"),
        ({"scheme": "weighted"}, ["body", "weights"], "weights"),
        ({"scheme": "sns"}, ["body", "limits"], "dq_min"),
        (
            {"scheme": "sns", "limits": {"dq_min": [1, 1, 1], "dq_max": [0, 2, 2]}},
            ["body", "limits", "dq_min", 0],
            "below",
        ),
        ({"scheme": "null-space"}, ["body", "dq0"], "objective"),
        ({"tasks": [{"task": "pointing", "velocity": [0, 0]}]}, ["body", "tasks", 0, "target"], "target"),
        (
            {
                "q": [0.0, 0.0, 0.0],
                "scheme": "weighted",
                "weights": [1, 1, 1],
                "tasks": [
                    {**XY, "components": ["x", "y"]},
                    {"task": "orientation", "components": ["phi"], "velocity": [0]},
                ],
            },
            ["body", "scheme"],
            "singular",
        ),
        ({"q": [0.1, 0.0, 0.0], "scheme": "pseudoinverse", "surprise": 1}, ["body", "surprise"], "Extra"),
    ],
)
def test_bad_requests_name_the_field(client, change, loc, words):
    body = {"robot": "3R", "q": Q3, "tasks": [XY], "scheme": "pseudoinverse"} | change
    detail = post(client, body, 422)["detail"]
    assert any(e["loc"] == loc and words in e["msg"] for e in detail), detail


def _spatial_tool(q):
    return chain(robots.robot("3R-spatial")).tool_position(q)


def test_spatial_pointing_in_every_scheme_family_meets_its_task(client):
    """Pointing the z axis of the 3R-spatial's last frame at a moving 3-D target: J dq = the velocity the task
    asks (velocity level), J ddq + drift = -Kd de/dt - Kp e (acceleration level), J from the engine's chain."""
    q, dq = [0.3, -0.4, 0.7], [0.2, 0.1, -0.3]
    target = (_spatial_tool(q) + [0.4, 0.3, 0.5]).tolist()
    task = {"task": "pointing", "target": target, "velocity": [0.1, 0, -0.2], "gain": 2.0}
    c = chain(robots.robot("3R-spatial"))
    state = evaluate(c, Task("pointing", target=tuple(target), target_velocity=(0.1, 0, -0.2), gain=2.0), q)
    for scheme in ({"scheme": "pseudoinverse"}, {"scheme": "damped", "damping": 1e-6}):
        out = post(client, {"robot": "3R-spatial", "q": q, "tasks": [task], **scheme})
        assert np.allclose(out["J"], state.J, atol=1e-12)
        assert np.allclose(state.J @ out["dq"], state.velocity, atol=1e-6)
        assert out["pointing"][0]["alignment"] == pytest.approx(state.details["alignment"])
    gains = {"Kp": 4.0, "Kd": 3.0, "acceleration": [0.5, 0.0, 0.1]}
    body = {"robot": "3R-spatial", "q": q, "dq": dq, "tasks": [task | gains], "scheme": "min-torque"}
    out = post(client, body)
    moving = Task(
        "pointing", target=tuple(target), target_velocity=(0.1, 0, -0.2), target_acceleration=(0.5, 0.0, 0.1)
    )
    s = evaluate(c, moving, q, dq)
    de = s.J @ dq - s.details["feedforward"]
    assert np.allclose(s.J @ out["ddq"] + s.dJdq, -3.0 * de - 4.0 * s.value, atol=1e-9)


@pytest.mark.parametrize(
    ("change", "loc", "words"),
    [
        ({"target": "tool"}, ["body", "tasks", 0, "target"], "undefined"),
        ({"target": None, "direction": [0, 0, 0]}, ["body", "tasks", 0, "direction"], "non-zero"),
        ({"velocity": [0.1, 0.2]}, ["body", "tasks", 0, "velocity"], "3 entries"),
    ],
)
def test_spatial_pointing_refusals_name_the_field(client, change, loc, words):
    """A target on the pointing axis' origin (the tool point) has no direction: a 422, never a 500."""
    q = [0.3, -0.4, 0.7]
    task = {"task": "pointing", "target": [1.0, 1.0, 1.0]} | change
    if task["target"] == "tool":
        task["target"] = _spatial_tool(q).tolist()
    for path, extra in (("/api/robots/redundancy", {}), ("/api/robots/redundancy/simulate", {"T": 0.1})):
        body = {"robot": "3R-spatial", "q": q, "tasks": [task], "scheme": "pseudoinverse", **extra}
        detail = post(client, body, 422, path=path)["detail"]
        assert any(e["loc"] == loc and words in e["msg"] for e in detail), detail


def test_simulate_points_along_a_fixed_direction(client):
    """No target, a direction [3]: the axis turns onto it, the error decaying as e^(-Kp t)."""
    body = {"robot": "3R-spatial", "q": [0.3, -0.4, 0.7], "scheme": "pseudoinverse", "T": 0.5, "samples": 6}
    body |= {"tasks": [{"task": "pointing", "direction": [0.2, 0.3, 1.0], "axis": "x"}], "Kp": 4.0}
    out = post(client, body, path="/api/robots/redundancy/simulate")
    error = np.linalg.norm(out["task_error"], axis=1)
    assert np.allclose(error, error[0] * np.exp(-4.0 * np.array(out["t"])), rtol=0.02) and error[0] > 0.1


def test_pointing_needs_a_planar_robot(client):
    body = {
        "robot": "3R-spatial",
        "q": Q3,
        "tasks": [{"task": "pointing", "target": [1, 1], "velocity": [0, 0]}],
        "scheme": "pseudoinverse",
    }
    detail = post(client, body, 422)["detail"]
    assert detail[0]["loc"][:3] == ["body", "tasks", 0] and "planar" in detail[0]["msg"]


CIRCLE = {
    "task": "position",
    "components": ["x", "y"],
    "trajectory": ["0.7 + 0.1*cos(t)", "0.4 + 0.1*sin(t)"],
}


def test_simulate_tracks_a_circle_with_the_null_space_raising_manipulability(client):
    body = {
        "robot": "4R",
        "q": [0.2, 0.5, 0.6, 0.4],
        "tasks": [CIRCLE],
        "scheme": "null-space",
        "objective": "manipulability",
        "T": 2.0,
        "samples": 21,
    }
    out = post(client, body, path="/api/robots/redundancy/simulate")
    assert len(out["t"]) == 21 and out["t"][-1] == pytest.approx(2.0)
    error = np.linalg.norm(out["task_error"], axis=1)
    assert error[-1] < 1e-3 < error[0]  # the feedback brings the tool onto the circle
    assert len(out["H"]) == 21
    # the joints follow the integrated velocities: q(t) from the samples' dq by the trapezoid rule
    q, dq, t = np.array(out["q"]), np.array(out["dq"]), np.array(out["t"])
    assert np.allclose(q[-1] - q[1], np.trapezoid(dq[1:], t[1:], axis=0), atol=0.05)


def test_simulate_sns_keeps_every_velocity_within_its_bounds(client):
    limits = {"dq_min": [-0.4] * 4, "dq_max": [0.4] * 4}
    fast = {**CIRCLE, "trajectory": ["0.7 + 0.2*cos(3*t)", "0.4 + 0.2*sin(3*t)"]}
    body = {
        "robot": "4R",
        "q": [0.2, 0.5, 0.6, 0.4],
        "tasks": [fast],
        "scheme": "sns",
        "limits": limits,
        "T": 2.0,
        "samples": 51,
    }
    out = post(client, body, path="/api/robots/redundancy/simulate")
    assert out["max_bound_excess"] <= 1e-9
    assert min(out["scale"]) < 1  # the fast circle needs more than the bounds allow at times


def test_simulate_pointing_at_a_moving_target(client):
    task = {"task": "pointing", "trajectory": ["-1 + 0.5*t", "5 - 0.5*t"], "wrap": True}
    body = {
        "robot": "4R",
        "values": {f"l{i}": 1.0 for i in range(1, 5)},
        "q": [0, math.pi / 2, 0, -math.pi / 4],
        "tasks": [task],
    }
    body |= {"scheme": "pseudoinverse", "T": 1.0, "Kp": 5.0, "samples": 11}
    out = post(client, body, path="/api/robots/redundancy/simulate")
    error = np.array(out["task_error"])[:, 0]
    t = np.array(out["t"])
    assert np.allclose(error, error[0] * np.exp(-5.0 * t), rtol=0.03)  # de/dt = -Kp e, at 1 kHz


def test_simulate_planar_pointing_at_acceleration_level(client):
    """The planar pointing task has its drift term now, so the acceleration-level scheme takes it: with
    d2e/dt2 = -Kd de/dt - Kp e the error of a still target decays without oscillating (Kd^2 = 4 Kp)."""
    task = {"task": "pointing", "trajectory": ["-1", "5"], "wrap": True}
    body = {
        "robot": "4R",
        "values": {f"l{i}": 1.0 for i in range(1, 5)},
        "q": [0, math.pi / 2, 0, -math.pi / 4],
        "dq": [0, 0, 0, 0],
        "tasks": [task],
    }
    body |= {"scheme": "acceleration", "T": 1.0, "Kp": 25.0, "Kd": 10.0, "samples": 11}
    out = post(client, body, path="/api/robots/redundancy/simulate")
    error = np.array(out["task_error"])[:, 0]
    t = np.array(out["t"])
    critically_damped = error[0] * (1 + 5.0 * t) * np.exp(-5.0 * t)  # from rest: e(0) = e0, de/dt(0) = 0
    assert np.allclose(error, critically_damped, atol=0.02 * abs(error[0]))


def test_simulate_min_torque_norm_at_acceleration_level(client):
    body = {
        "robot": "3R",
        "q": [0.3, 0.5, -0.4],
        "dq": [0, 0, 0],
        "tasks": [CIRCLE | {"trajectory": ["0.7 + 0.1*cos(t)", "0.3 + 0.1*sin(t)"]}],
    }
    body |= {"scheme": "min-torque", "weight": "inverse-inertia", "T": 1.0, "rate": 500, "samples": 11}
    out = post(client, body, path="/api/robots/redundancy/simulate")
    assert len(out["tau"]) == 11 and np.isfinite(out["tau"]).all()
    assert np.allclose(out["dq_norm"], np.linalg.norm(out["dq"], axis=1)) and out["dq_growth"] is None


def test_simulate_follows_a_reference_with_a_kink(client):
    """abs() is in the grammar: its derivative jumps and its second holds an impulse numpy cannot print
    (a 500 before); the loop tracks the kinked reference, and the error is small again after the kink."""
    body = {"robot": "4R", "q": [0.2, 0.5, 0.6, 0.4], "scheme": "pseudoinverse", "T": 1.0, "samples": 11}
    body["tasks"] = [{**CIRCLE, "trajectory": ["0.7 + 0.2*abs(t - 0.5)", "0.4"]}]
    out = post(client, body, path="/api/robots/redundancy/simulate")
    error = np.linalg.norm(out["task_error"], axis=1)
    assert np.isfinite(error).all() and error[-1] < 0.2 * error[0]


@pytest.mark.parametrize(
    ("change", "loc"),
    [
        ({"T": 60, "rate": 10000}, ["body", "T"]),
        (
            {"tasks": [{**CIRCLE, "trajectory": ["__import__('os')", "t"]}]},
            ["body", "tasks", 0, "trajectory", 0],
        ),
        ({"tasks": [{**CIRCLE, "trajectory": ["t"]}]}, ["body", "tasks", 0, "trajectory"]),
        ({"tasks": [{**CIRCLE, "trajectory": ["t", "zz*t"]}]}, ["body", "tasks", 0, "trajectory", 1]),
    ],
)
def test_simulate_refusals(client, change, loc):
    body = {
        "robot": "4R",
        "q": [0.2, 0.5, 0.6, 0.4],
        "tasks": [CIRCLE],
        "scheme": "pseudoinverse",
        "T": 1.0,
    } | change
    detail = post(client, body, 422, path="/api/robots/redundancy/simulate")["detail"]
    assert any(e["loc"] == loc for e in detail), detail


def test_a_long_simulation_is_stopped_at_its_time_limit(client, monkeypatch):
    """Admitted like the other robot solves, with a CPU-time limit (here 0.2 s): a 422 saying so, not a hang."""
    import app.api.redundancy as route

    monkeypatch.setattr(route, "SOLVE_SECONDS", 0.2)
    body = {"robot": "4R", "q": [0.2, 0.5, 0.6, 0.4], "tasks": [CIRCLE], "scheme": "null-space"}
    body |= {"objective": "manipulability", "T": 60.0, "rate": 3000.0}
    response = client.post("/api/robots/redundancy/simulate", json=body)
    # 503 only if the loaded machine could not give the job its 0.2 s of CPU in time
    assert response.status_code in (422, 503), response.text
    if response.status_code == 422:
        assert response.json()["detail"][0]["type"] == "time_limit"
