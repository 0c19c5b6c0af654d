"""The routes with a description's friction, payloads, base, quotients and absolute link angles
(FastAPI's TestClient, the app without its lab): /api/robots/model lists their steps, /dynamics adds
them, the robot's page shows their tables, the checker reads tau with sign() and M in the robot's own
coordinates, and each bad one is a 422 naming its field."""

from copy import deepcopy

import numpy as np
import pytest

from app import robots
from app.robots.newton_euler import NewtonEuler
from app.robots.pinocchio_chain import PinocchioChain
from tests.robots.test_robots_absolute import absolute
from tests.robots.test_robots_base import ROBOTS as BASES
from tests.robots.test_robots_base import with_base
from tests.robots.test_robots_friction import ROBOTS as FRICTIONS
from tests.robots.test_robots_friction import _friction, with_friction
from tests.robots.test_robots_payloads import ROBOTS as PAYLOADS
from tests.robots.test_robots_payloads import with_payloads
from tests.robots.test_robots_rational import FOLDED


def test_the_api_gives_positions_in_the_world_frame(client):
    data = BASES["2R vertical"]
    body = client.post("/api/robots/model", json={"robot": data}).json()
    p_ee = next(st for st in body["steps"] if st["key"] == "p_ee")["text"]
    assert "h0" in p_ee and "1/10" in p_ee, p_ee  # the base's lift and offset
    q = [0.3, -0.2]
    answer = client.post(
        "/api/robots/dynamics", json={"robot": data, "q": q, "dq": [0, 0], "ddq": [0, 0]}
    ).json()
    d = robots.robot(data)
    np.testing.assert_allclose(answer["tool_position"], NewtonEuler(d).tool_position(q), atol=1e-12)
    bad = client.post(
        "/api/robots/model", json={"robot": with_base("2R", {"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]})}
    )
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"][-2:] == ["base", "rotation"], bad.json()
    links = client.post("/api/robots/share", json={"robot": data}).json()
    page = client.get(links["page"])
    assert page.status_code == 200 and 'class="base"' in page.text


def test_the_api_takes_payloads_and_the_page_shows_them(client):
    data = PAYLOADS["2R"]
    body = client.post("/api/robots/model", json={"robot": data}).json()
    assert "p_p1" in {st["key"] for st in body["steps"]} and "mp" in body["dynamic_parameters"]
    q, dq, ddq = [0.3, -0.2], [0.5, -1.0], [0.1, 0.2]
    answer = client.post("/api/robots/dynamics", json={"robot": data, "q": q, "dq": dq, "ddq": ddq}).json()
    d = robots.robot(data)
    np.testing.assert_allclose(answer["tau"], PinocchioChain(d).tau(q, dq, ddq), rtol=0, atol=1e-10)
    links = client.post("/api/robots/share", json={"robot": data}).json()
    page = client.get(links["page"])
    assert page.status_code == 200 and 'class="payloads"' in page.text and 'data-step="p_p1"' in page.text
    bad = client.post("/api/robots/model", json={"robot": with_payloads("2R", [{"link": 3, "mass": 1}])})
    assert bad.status_code == 422, bad.text
    assert bad.json()["detail"][0]["loc"][-3:] == ["payloads", 0, "link"], bad.json()


def test_the_api_derives_shows_and_checks_friction(client):
    """/api/robots/model lists tau_f as a step and the friction's coefficients; /dynamics adds it to
    tau; the robot's page shows the friction table and the step; the checker judges tau with sign()."""
    data = FRICTIONS["2R named"]
    model = client.post("/api/robots/model", json={"robot": data})
    assert model.status_code == 200, model.text
    body = model.json()
    steps = {st["key"]: st for st in body["steps"]}
    assert steps["tau_f"]["text"] == "[dq1*fv1 + fc1*sign(dq1), dq2*fv2 + fc2*sign(dq2)]"
    assert {"fv1", "fc1", "fv2", "fc2"} <= set(body["dynamic_parameters"])
    assert body["units"]["fv1"] == "N m s/rad" and body["units"]["fc1"] == "N m"
    q, dq, ddq = [0.3, -0.2], [0.5, -1.0], [0.1, 0.2]
    with_f = client.post("/api/robots/dynamics", json={"robot": data, "q": q, "dq": dq, "ddq": ddq}).json()
    without = client.post("/api/robots/dynamics", json={"robot": "2R", "q": q, "dq": dq, "ddq": ddq}).json()
    np.testing.assert_allclose(
        np.array(with_f["tau"]) - without["tau"], _friction(data, np.array(dq)), rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(with_f["c"], without["c"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array(with_f["Y"]) @ with_f["coefficients"], with_f["tau"], atol=1e-10)
    links = client.post("/api/robots/share", json={"robot": data}).json()
    page = client.get(links["page"])
    assert page.status_code == 200 and 'class="friction"' in page.text and 'data-step="tau_f"' in page.text
    tau2 = next(st for st in body["steps"] if st["key"] == "tau")["text"].split(", ")[1].rstrip("]")
    right = client.post("/api/check", json={"robot": data, "quantity": "tau2", "answer": tau2}).json()
    assert right["correct"] is True, right
    wrong = tau2.replace("fc2*sign(dq2)", "fc2")
    verdict = client.post("/api/check", json={"robot": data, "quantity": "tau2", "answer": wrong}).json()
    assert verdict["correct"] is False and "could not be evaluated" not in verdict["feedback"], verdict


@pytest.mark.parametrize(
    ("friction", "where"),
    [
        ([{"viscous": -1}, {}], ("friction", 0, "viscous")),
        ([{"viscous": 1}], ("friction",)),
        ([{"viscous": 1}, {"stiction": 1}], ("friction", 1, "stiction")),
    ],
)
def test_bad_friction_is_a_422_naming_the_field(client, friction, where):
    answer = client.post("/api/robots/model", json={"robot": with_friction("2R", friction)})
    assert answer.status_code == 422, answer.text
    loc = answer.json()["detail"][0]["loc"]
    assert any(tuple(loc[i : i + len(where)]) == where for i in range(len(loc))), loc


def test_minimum_time_takes_friction(client):
    """T* with friction (viscous ~ 1/T, Coulomb unscaled): the route's T* keeps every torque within its
    bound by the dynamics route's own tau, and a slightly shorter T breaks one."""
    data = FRICTIONS["2R named"]
    body = {"robot": data, "q": ["pi*s^2*(3 - 2*s)", "s"], "tau_max": [50, 50]}
    answer = client.post("/api/robots/min-time", json=body)
    assert answer.status_code == 200, answer.text
    T = answer.json()["T_star"]
    s = np.linspace(0, 1, 401)

    def worst(T: float) -> float:
        out = []
        for x in s:
            q = [np.pi * x**2 * (3 - 2 * x), x]
            dq = [np.pi * 6 * x * (1 - x) / T, 1 / T]
            ddq = [np.pi * 6 * (1 - 2 * x) / T**2, 0.0]
            out.append(
                client.post(
                    "/api/robots/dynamics", json={"robot": data, "q": q, "dq": dq, "ddq": ddq}
                ).json()["tau"]
            )
        return float(np.max(np.abs(out)) / 50)

    assert worst(T) <= 1 + 1e-6
    assert worst(T * 0.99) > 1


def test_the_redundancy_torques_of_a_robot_with_friction_include_it(client):
    """min-torque's tau at its ddq equals the dynamics route's M ddq + c + g + tau_f."""
    data = with_friction(
        "3R", [{"viscous": "fv1", "coulomb": 0.4}, {"viscous": 0.2}, {"coulomb": "fc3"}], fv1=0.3, fc3=0.5
    )
    q, dq = [0.2, 0.3, 0.4], [0.5, -0.2, 0.1]
    task = {"task": "position", "components": ["x", "y"], "acceleration": [1.0, -0.5]}
    body = {"robot": data, "q": q, "dq": dq, "tasks": [task], "scheme": "min-torque", "weight": "identity"}
    out = client.post("/api/robots/redundancy", json=body)
    assert out.status_code == 200, out.text
    out = out.json()
    dyn = client.post(
        "/api/robots/dynamics", json={"robot": data, "q": q, "dq": dq, "ddq": out["ddq"]}
    ).json()
    np.testing.assert_allclose(out["tau"], dyn["tau"], atol=1e-9)
    plain = client.post(
        "/api/robots/dynamics", json={"robot": "3R", "q": q, "dq": dq, "ddq": out["ddq"]}
    ).json()
    assert not np.allclose(out["tau"], plain["tau"], atol=1e-3)  # the friction is there


def test_the_model_route_and_the_checker_take_a_quotient(client):
    body = client.post("/api/robots/model", json={"robot": FOLDED})
    assert body.status_code == 200, body.text
    m22 = body.json()["M"]["text"]
    assert "mp" in m22 and "_e" not in m22
    # M22 of the folded link: I2 + m2 dc2^2 + mp l2^2 about joint 2, whichever form it is typed in
    right = client.post(
        "/api/check", json={"robot": FOLDED, "quantity": "M22", "answer": "I2 + m2*dc2^2 + mp*l2^2"}
    ).json()
    assert right["correct"] is True, right
    wrong = client.post(
        "/api/check", json={"robot": FOLDED, "quantity": "M22", "answer": "I2 + m2*dc2^2"}
    ).json()
    assert wrong["correct"] is False, wrong
    zero = deepcopy(FOLDED)
    zero["links"][1]["mass"] = "m2*mp/(mp - 1.5)"
    refused = client.post("/api/robots/model", json={"robot": zero})
    assert refused.status_code == 422, refused.text
    assert "denominator" in refused.text and "mass" in refused.text


def test_the_model_route_and_the_checker_read_absolute_angles(client):
    data = absolute("2R")
    body = client.post("/api/robots/model", json={"robot": data})
    assert body.status_code == 200, body.text
    assert "q2 - q1" in body.json()["M"]["text"] or "q1 - q2" in body.json()["M"]["text"]

    def check(answer: str) -> dict:
        return client.post("/api/check", json={"robot": data, "quantity": "M12", "answer": answer}).json()

    assert check("m2*l1*dc2*cos(q2 - q1)")["correct"] is True
    assert check("I2 + m2*dc2^2 + m2*l1*dc2*cos(q2)")["correct"] is False  # the relative angles' M12
    page = client.get(client.post("/api/robots/share", json={"robot": data}).json()["page"])
    assert page.status_code == 200 and 'class="coordinates"' in page.text
    refused = client.post("/api/robots/model", json={"robot": absolute("rp-2024-09-19")})
    assert refused.status_code == 422 and "coordinates" in refused.text, refused.text
