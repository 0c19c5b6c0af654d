"""Repeated questions to Ex. 1, 2 and 5 are answered from kept bytes: the same answer as the solvers give."""

import dataclasses

import numpy as np
import orjson
import pytest
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.api import ex1, ex2, ex5
from app.api.fastjson import AnswerCache, all_checked, checked, exact
from app.errors import RequestError
from app.exercises import ex1 as ex1_solver
from app.exercises import ex2 as ex2_solver
from app.exercises import ex5 as ex5_solver
from app.exercises.rp import DEFAULT_ROBOT, Robot
from app.exercises.trajectory import Trajectory
from app.main import create_app
from app.settings import Settings
from tests.strategies import robots


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app(Settings(lab=False)), raise_server_exceptions=False) as c:
        yield c


def inverse_dynamics(client, trajectory: dict, samples: int) -> dict:
    response = client.post("/api/ex5/inverse-dynamics", json={"trajectory": trajectory, "samples": samples})
    assert response.status_code == 200, response.text
    return orjson.loads(response.content)


def test_each_repeat_answers_the_solvers_values_for_its_own_question(client):
    questions = [
        ({"a": 0.3, "b": 0.6, "k": 0.4, "T": 2.0}, 50),
        ({"a": 0.3, "b": 0.6, "k": 0.4, "T": 2.5}, 50),
        ({"a": 0.3, "b": 0.6, "k": 0.4, "T": 2.0}, 60),
        ({"a": -0.2, "b": 0.9, "k": 0.7, "T": 1.0}, 50),
    ]
    for _ in range(3):  # the second and third rounds come from the cache
        for trajectory, samples in questions:
            got = inverse_dynamics(client, trajectory, samples)
            t, tau = ex5_solver.inverse_dynamics(DEFAULT_ROBOT, Trajectory(**trajectory), samples)
            np.testing.assert_array_equal(got["t"], t)
            np.testing.assert_array_equal(got["tau1"], tau[:, 0])
            np.testing.assert_array_equal(got["tau2"], tau[:, 1])
            traj = Trajectory(**trajectory)
            body = client.post("/api/ex2/momentum-integral", json={"trajectory": trajectory}).json()
            np.testing.assert_array_equal(body["h"], ex2_solver.momentum_integral(DEFAULT_ROBOT, traj))


def test_a_question_that_raised_is_not_kept_and_asked_again():
    cache, calls = AnswerCache(4), []

    def refused():
        calls.append(1)
        raise ValueError("overflow")

    for _ in range(2):
        with pytest.raises(ValueError, match="overflow"):
            cache.get(exact(1.0), refused)
    assert len(calls) == 2 and not cache.answers


def test_the_cache_keeps_its_size_and_drops_the_least_recently_asked():
    cache = AnswerCache(2)
    asked = []

    def answer(n):
        asked.append(n)
        return {"n": n}

    for n in (1, 2, 1, 3, 1, 2):
        assert orjson.loads(cache.get(exact(n), lambda n=n: answer(n)).body) == {"n": n}
    assert asked == [1, 2, 3, 2]  # 1 stayed (asked again before 3 came), 2 was the one dropped
    assert len(cache.answers) == 2


def test_zero_and_minus_zero_are_different_questions():
    assert exact(0.0) != exact(-0.0)
    assert exact(0.3, 1.0) == exact(0.3, 1)


def test_the_routes_keep_bounded_caches():
    assert 0 < ex5.ANSWERS.size <= 64 and 0 < ex2.ANSWERS.size <= 1024 and 0 < ex1.ANSWERS.size <= 4096


def solver_bytes(arrays: dict, **rest) -> bytes:
    """What a route answered before it kept answers: each result as a float array, serialized by orjson."""
    named = {name: np.ascontiguousarray(values, dtype=float) for name, values in arrays.items()}
    return orjson.dumps({**named, **rest}, option=orjson.OPT_SERIALIZE_NUMPY)


def ex1_question(robot: Robot, numbers: list[float]) -> tuple[str, dict, bytes]:
    q, dq, ddq = numbers[0:2], numbers[2:4], numbers[4:6]
    d = ex1_solver.dynamics(robot, q, dq, ddq)
    expected = solver_bytes({name: getattr(d, name) for name in ex1.TERMS})
    return "/api/ex1/dynamics", {"robot": robot.as_dict(), "q": q, "dq": dq, "ddq": ddq}, expected


def ex2_question(robot: Robot, numbers: list[float]) -> tuple[str, dict, bytes]:
    traj = trajectory_of(numbers)
    h, h_quadrature = ex2_solver.momentum_integral(robot, traj), ex2_solver.momentum_quadrature(robot, traj)
    expected = solver_bytes(
        {"h": h, "h_quadrature": h_quadrature}, independent_of=ex2_solver.independent_of()
    )
    return "/api/ex2/momentum-integral", {"robot": robot.as_dict(), "trajectory": traj.as_dict()}, expected


def ex5_question(robot: Robot, numbers: list[float]) -> tuple[str, dict, bytes]:
    traj, samples, horizontal = trajectory_of(numbers), 7 + int(abs(numbers[5]) * 10), robot.replace(g0=0.0)
    t, tau = ex5_solver.inverse_dynamics(horizontal, traj, samples)
    expected = solver_bytes(
        {"t": t, "tau1": tau[:, 0], "tau2": tau[:, 1]}, tau1_peak=ex5_solver.tau1_peak(horizontal, traj)
    )
    body = {"robot": robot.as_dict(), "trajectory": traj.as_dict(), "samples": samples}
    return "/api/ex5/inverse-dynamics", body, expected


def trajectory_of(numbers: list[float]) -> Trajectory:
    a, b, k, T = numbers[:4]
    return Trajectory(a=a, b=0.1 + abs(b), k=0.1 + abs(k), T=0.5 + abs(T))


QUESTIONS = {"ex1": ex1_question, "ex2": ex2_question, "ex5": ex5_question}


@pytest.mark.parametrize("route", QUESTIONS)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    robot=robots,
    numbers=st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6),
    changed=st.integers(0, 13),
    delta=st.floats(0.01, 0.5),
)
def test_a_changed_number_gets_its_own_answer_and_a_repeat_the_same_bytes(
    client, route, robot, numbers, changed, delta
):
    # Each of the 8 robot parameters and 6 numbers of the question changed in turn: a key that
    # missed one would answer the changed question with the first one's kept bytes.
    ask = QUESTIONS[route]
    other_robot, other_numbers = robot, list(numbers)
    if changed < 8:
        field = dataclasses.fields(Robot)[changed].name
        other_robot = robot.replace(**{field: getattr(robot, field) + delta})
    else:
        other_numbers[changed - 8] += delta
    first, second = ask(robot, numbers), ask(other_robot, other_numbers)
    for path, body, expected in (first, second, first, second):
        response = client.post(path, json=body)
        assert response.status_code == 200, response.text
        assert response.content == expected


def first_refusal(check) -> tuple:
    with pytest.raises(RequestError) as refused:
        check()
    return refused.value.loc, refused.value.msg


def test_all_checked_names_the_first_result_that_is_not_finite():
    arrays = all_checked({"M": [[1.0, 2.0], [3.0, 4.0]], "c": [5, 6]})
    assert [a.dtype for a in arrays.values()] == [np.float64, np.float64]
    assert all(a.flags.c_contiguous for a in arrays.values())
    for values in ({"M": [[1.0, np.inf]], "c": [np.nan]}, {"M": [[1.0]], "c": [0.0, -np.inf]}):

        def one_by_one(values=values):
            for name, value in values.items():
                checked(name, value)

        assert first_refusal(lambda values=values: all_checked(values)) == first_refusal(one_by_one)


def test_a_torque_that_overflows_is_refused_naming_its_column():
    # The schema's bounds keep a request's numbers from this; the solvers' Robot takes any finite one.
    # tau2 / tau1 is about b k / (k^2 + l1^2): the second one alone overflows when b is large
    for robot, traj, name in (
        (Robot(m2=1e300), Trajectory(b=1e10, T=1e-3), "tau1"),
        (Robot(m2=1e280), Trajectory(b=1e20, k=1.0, T=1.0), "tau2"),
    ):
        loc, msg = first_refusal(lambda robot=robot, traj=traj: ex5.inverse_dynamics(robot, traj, 5))
        assert loc == ("body",) and msg.startswith(f"The result {name} is not a finite number")
