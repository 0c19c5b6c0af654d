"""The /api/robots/ routes (docs/api.md): presets, the symbolic model, dynamics, and every way to be refused."""

import copy

import numpy as np
import pytest

from app import robots
from app.robots.newton_euler import NewtonEuler

CONTRACT_NAMES = {
    "rp-2024-09-19",
    "2R",
    "3R",
    "4R",
    "PR",
    "PP",
    "RPR",
    "PRR",
    "PPR",
    "PRP",
    "3R-spatial",
    "RRP-polar",
    "RPP-cylindrical",
}


def six_joint_arm() -> dict:
    row = {"type": "R", "alpha": 0, "a": "l", "d": 0, "theta": 0}
    link = {"mass": "m", "com": ["-l/2", 0, 0], "inertia": {"zz": "J"}}
    return {
        "name": "planar 6R",
        "joints": [dict(row) for _ in range(6)],
        "links": [copy.deepcopy(link) for _ in range(6)],
        "gravity": [0, "-g0", 0],
        "parameters": {"l": 0.3, "m": 1.0, "J": 0.01, "g0": 9.81},
    }


def test_presets_list_every_robot_the_contract_names(client):
    body = client.get("/api/robots/presets").json()
    assert set(body["presets"]) >= CONTRACT_NAMES
    assert all(isinstance(v, str) and v for v in body["presets"].values())
    # every full description the route gives is itself a valid robot
    for name, description in body["robots"].items():
        assert robots.describe(description).n >= 1, name


def test_model_of_the_3r_in_the_contract_form(client):
    body = client.post("/api/robots/model", json={"robot": "3R"}).json()
    assert body["n"] == 3 and body["joint_types"] == "RRR" and body["planar"]
    for key in ("M", "c", "g", "Y"):
        assert set(body[key]) == {"latex", "text"}
    assert len(body["C"]) == 3
    assert body["r"] == len(body["coefficients"]) == 6
    keys = [st["key"] for st in body["steps"]]
    for expected in (
        "p_c1",
        "v_c3",
        "omega_2",
        "T3",
        "T",
        "M",
        "C1",
        "c",
        "S",
        "N",
        "U",
        "g",
        "tau",
        "a",
        "Y",
    ):
        assert expected in keys
    assert body["units"]["l1"] == "m" and body["units"]["m1"] == "kg" and body["units"]["g0"] == "m/s^2"
    assert {case["name"] for case in body["special_cases"]} >= {"g0"}


def test_the_exam_robot_through_the_general_route_has_the_exams_coefficients(client):
    body = client.post("/api/robots/model", json={"robot": "rp-2024-09-19"}).json()
    texts = [a["text"] for a in body["coefficients"]]
    assert texts == ["I1 + I2 + dc1**2*m1 + l1**2*m2", "m2", "dc1*m1 + l1*m2"]
    assert body["r"] == 3


def test_dynamics_tau_equals_M_ddq_plus_c_plus_g_and_Y_a(client):
    rng = np.random.default_rng(5)
    for name in ("3R", "PRP", "3R-spatial"):
        d = robots.robot(name)
        q, dq, ddq = (rng.uniform(-1, 1, d.n).tolist() for _ in range(3))
        body = client.post("/api/robots/dynamics", json={"robot": name, "q": q, "dq": dq, "ddq": ddq}).json()
        M, c, g, tau = (np.array(body[k]) for k in ("M", "c", "g", "tau"))
        np.testing.assert_allclose(M @ ddq + c + g, tau, atol=1e-10)
        np.testing.assert_allclose(np.array(body["Y"]) @ np.array(body["coefficients"]), tau, atol=1e-10)
        # an independent route: the numeric Newton-Euler recursion
        np.testing.assert_allclose(NewtonEuler(d).tau(q, dq, ddq), tau, atol=1e-10)
        assert body["method"] == "symbolic"


def test_dynamics_value_overrides_change_the_answer(client):
    state = {"q": [0.3, 0.2, 0.1], "dq": [0, 0, 0], "ddq": [0, 0, 0]}
    plain = client.post("/api/robots/dynamics", json={"robot": "3R", **state}).json()
    m3 = robots.robot("3R").values["m3"]
    heavier = client.post(
        "/api/robots/dynamics", json={"robot": "3R", **state, "values": {"m3": 2 * m3}}
    ).json()
    assert heavier["g"][2] == pytest.approx(plain["g"][2] * 2)  # g3 is proportional to m3
    wrong = client.post("/api/robots/dynamics", json={"robot": "3R", **state, "values": {"zz": 1.0}})
    assert wrong.status_code == 422 and wrong.json()["detail"][0]["loc"][-1] == "zz"


def test_a_six_joint_arm_of_a_derivation_of_minutes_is_refused_symbolically_and_computed_numerically(client):
    arm = six_joint_arm()  # its derivation takes seconds; with many-term centres of mass, minutes
    for link in arm["links"]:
        link["com"] = ["-l/2 + u*v - w", "u - v + w", "w*u + v - u"]
    arm["parameters"] |= {"u": 0.0, "v": 0.0, "w": 0.0}
    refused = client.post("/api/robots/model", json={"robot": arm})
    assert refused.status_code == 422
    message = refused.json()["detail"][0]["msg"]
    assert "kinetic energy multiplies" in message and "would take minutes" in message, message
    state = {"q": [0.1] * 6, "dq": [0.2] * 6, "ddq": [0.3] * 6}
    body = client.post("/api/robots/dynamics", json={"robot": arm, **state}).json()
    assert body["method"] == "newton-euler" and body["Y"] is None
    M, c, g, tau = (np.array(body[k]) for k in ("M", "c", "g", "tau"))
    np.testing.assert_allclose(M @ state["ddq"] + c + g, tau, atol=1e-10)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def hostile_descriptions():
    base = robots.preset("2R")

    def changed(path, value):
        d = copy.deepcopy(base)
        target = d
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
        return d

    seven = copy.deepcopy(base)
    seven["joints"] = [dict(base["joints"][0]) for _ in range(7)]
    seven["links"] = [copy.deepcopy(base["links"][0]) for _ in range(7)]
    missing = copy.deepcopy(base)
    del missing["parameters"]["m2"]
    return {
        "no joints": ({**base, "joints": [], "links": []}, ("joints",)),
        "seven joints": (seven, ("joints",)),
        "unknown type": (changed(["joints", 0, "type"], "S"), ("joints", 0, "type")),
        "zero mass": (changed(["links", 1, "mass"], 0), ("links", 1, "mass")),
        "negative mass expression": (changed(["links", 1, "mass"], "m2 - 10"), ("links", 1, "mass")),
        "missing value": (missing, ("links", 1, "mass")),
        "import": (changed(["links", 0, "mass"], "__import__('os')"), ("links", 0, "mass")),
        "long expression": (changed(["joints", 0, "a"], "l1+" * 3000 + "l1"), ("joints", 0, "a")),
        "attribute": (changed(["links", 0, "mass"], "m1.real"), ("links", 0, "mass")),
        "joint variable as a name": (changed(["parameters", "q1"], 1.0), ("parameters", "q1")),
        "huge number": (changed(["parameters", "l1"], 1e300), ("parameters", "l1")),
        "not positive definite": (singular_rp(), ("links",)),
        "a power too large to derive": (
            changed(["links", 0, "com"], ["(l1 + l2 + dc1 + dc2)^8", 0, 0]),
            ("links", 0, "com", 0),
        ),
    }


def singular_rp() -> dict:
    """The exam's robot with I1 = I2 = dc1 = 0: M(q) is singular at q2 = 0."""
    d = robots.preset("rp-2024-09-19")
    d["parameters"].update(I1=0, I2=0, dc1=0)
    return d


def contains(loc: list, where: tuple) -> bool:
    """`where` appears in `loc` as a contiguous run (pydantic adds the union member's name before it)."""
    return any(tuple(loc[i : i + len(where)]) == where for i in range(len(loc)))


@pytest.mark.parametrize("case", list(hostile_descriptions()))
def test_a_description_that_is_not_a_robot_is_a_422_naming_the_field(client, case):
    description, where = hostile_descriptions()[case]
    answer = client.post("/api/robots/model", json={"robot": description})
    assert answer.status_code == 422, answer.text
    loc = answer.json()["detail"][0]["loc"]
    assert loc[:2] == ["body", "robot"] and contains(loc, where), loc


def test_non_finite_numbers_are_a_422(client):
    text = '{"robot": {"joints": [{"type": "R", "a": NaN}], "links": [{"mass": 1}]}}'
    answer = client.post("/api/robots/model", content=text, headers={"Content-Type": "application/json"})
    assert answer.status_code == 422


def test_a_check_about_a_robot_judges_its_own_quantities(client):
    right = client.post("/api/check", json={"robot": "2R", "quantity": "M22", "answer": "I2 + m2*dc2^2"})
    assert right.status_code == 200 and right.json()["correct"] is True
    wrong = client.post(
        "/api/check", json={"robot": "2R", "quantity": "M12", "answer": "I2 + m2*(dc2^2 - l1*dc2*cos(q2))"}
    )
    assert (
        wrong.status_code == 200 and wrong.json()["correct"] is False and "sign" in wrong.json()["feedback"]
    )
    unknown = client.post("/api/check", json={"robot": "2R", "quantity": "M33", "answer": "1"})
    assert unknown.status_code == 422 and "M22" in unknown.json()["detail"][0]["msg"]
    foreign = client.post("/api/check", json={"robot": "2R", "quantity": "M22", "answer": "I3"})
    assert foreign.status_code == 422  # I3 is not a name of the 2R


def test_an_unknown_preset_is_a_422(client):
    assert client.post("/api/robots/model", json={"robot": "9R"}).status_code == 422


def test_an_angle_with_irrational_sine_is_derived_numerically_only(client):
    arm = robots.preset("2R")
    arm["joints"][0]["alpha"] = "pi/3"  # the arm leaves the plane; sin(pi/3) is irrational
    refused = client.post("/api/robots/model", json={"robot": arm})
    assert refused.status_code == 422 and "multiples of pi/2" in refused.json()["detail"][0]["msg"]
    body = client.post(
        "/api/robots/dynamics", json={"robot": arm, "q": [0.2, 0.3], "dq": [1, 0], "ddq": [0, 1]}
    )
    assert body.status_code == 200 and body.json()["method"] == "newton-euler"


def test_a_known_shape_at_new_values_answers_its_own_name_values_and_verdict(client):
    """The model of a shape answered already (the 2R at other values, by another name) keeps the
    shape's printed steps and answers its own name, values and verdict, in ModelOut's own bytes."""
    from app.api.robots import ModelOut
    from app.robots.definiteness import definiteness

    first = robots.preset("2R")
    second = copy.deepcopy(first) | {"name": "another 2R"}
    second["parameters"] = {k: round(1.25 * v, 6) for k, v in first["parameters"].items()}
    a = client.post("/api/robots/model", json={"robot": first})
    b = client.post("/api/robots/model", json={"robot": second})
    assert a.status_code == b.status_code == 200, b.text
    assert ModelOut.model_validate_json(b.content).model_dump_json().encode() == b.content
    A, B = a.json(), b.json()
    d = robots.robot(second)
    m = robots.model(d)
    assert B["name"] == "another 2R" and B["parameters"] == second["parameters"]
    assert B["positive_definite"] == definiteness(d, m.M, m.q).shown
    own = {"name", "parameters", "positive_definite", "dynamic_parameters", "units"}
    assert {k: v for k, v in A.items() if k not in own} == {k: v for k, v in B.items() if k not in own}
    assert A["parameters"] != B["parameters"]


def zeroed(name: str, names: tuple[str, ...]) -> dict:
    """The preset with the given centre-of-mass names written as 0 in its links: a new robot."""
    data = robots.preset(name)
    for link in data["links"]:
        for other in names:
            link["com"] = [e.replace(other, "0") if isinstance(e, str) else e for e in link["com"]]
    for other in names:
        data["parameters"].pop(other, None)
    return data


@pytest.mark.parametrize("name", ["RPR", "rp-2024-09-19", "3R"])
def test_each_special_case_rank_is_the_rank_of_the_robot_with_those_names_at_zero(client, name):
    """r of a special case (one centre-of-mass name at 0, or a pair losing more than each alone) is r of
    the robot written with them 0, derived anew; a balanced link is named as such, a prismatic offset not."""
    body = client.post("/api/robots/model", json={"robot": name}).json()
    cases = [c for c in body["special_cases"] if c["name"] != "g0"]
    assert cases
    for case in cases:
        names = tuple(case["names"])
        again = client.post("/api/robots/model", json={"robot": zeroed(name, names)})
        assert again.status_code == 200, again.text[:300]
        assert again.json()["r"] == case["r"], case
    meanings = {c["name"]: c["meaning"] for c in cases}
    if name == "RPR":
        assert "balanced" in meanings["dc3"] and "balanced" not in meanings["dc2"]  # joint 2 is prismatic
        assert "link 2's centre of mass at frame 2's origin, joint 2 being prismatic" in meanings["dc2"]
        assert meanings["dc2, dc3"].startswith("dc2 = dc3 = 0 together (link 2's centre of mass at frame 2's")
        assert "r drops from 5 to 3 (2 coefficients fewer)" in meanings["dc2, dc3"]


def test_two_offsets_of_one_link_are_named_alone_and_balanced_together(client):
    """Link 2 of a 2R with its centre of mass at (rcx2 - l2, rcy2) in frame 2: each offset at 0 alone
    is that offset gone (its link still off its axis, not balanced); both at 0 put the centre on joint
    2's axis (r drops by 2, flagged as a pair); each r is the robot written with those names 0."""
    robot = robots.preset("2R")
    robot["links"][1]["com"] = ["rcx2 - l2", "rcy2", 0]
    robot["parameters"] = {**robot["parameters"], "rcx2": -0.2, "rcy2": 0.05}
    del robot["parameters"]["dc2"]
    body = client.post("/api/robots/model", json={"robot": robot})
    assert body.status_code == 200, body.text[:300]
    cases = {c["name"]: c for c in body.json()["special_cases"]}
    r = body.json()["r"]
    assert cases["rcy2"]["meaning"].startswith(
        "rcy2 = 0 (link 2's centre of mass with no offset along y2, joint 2 being revolute)"
    )
    assert "balanced" not in cases["rcx2"]["meaning"] and "along x2" in cases["rcx2"]["meaning"]
    pair = cases["rcx2, rcy2"]
    assert pair["meaning"].startswith(
        "rcx2 = rcy2 = 0 together (link 2's centre of mass on joint 2's axis: a balanced link)"
    )
    assert pair["r"] == r - 2 and cases["rcx2"]["r"] == cases["rcy2"]["r"] == r - 1
    for case in (cases["rcx2"], cases["rcy2"], pair):
        zeroed = copy.deepcopy(robot)
        names = case["names"] or [case["name"]]
        zeroed["links"][1]["com"] = [
            "-l2" if "rcx2" in names else "rcx2 - l2",
            0 if "rcy2" in names else "rcy2",
            0,
        ]
        for name in names:
            zeroed["parameters"].pop(name)
        again = client.post("/api/robots/model", json={"robot": zeroed})
        assert again.status_code == 200, again.text[:300]
        assert again.json()["r"] == case["r"], case
