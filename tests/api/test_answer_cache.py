"""Repeated questions to Ex. 2 and Ex. 5 are answered from kept bytes: the same answer as the solvers give."""

import numpy as np
import orjson
import pytest
from fastapi.testclient import TestClient

from app.api import ex2, ex5
from app.api.fastjson import AnswerCache, exact
from app.exercises import ex2 as ex2_solver
from app.exercises import ex5 as ex5_solver
from app.main import create_app
from app.robot import DEFAULT_ROBOT
from app.settings import Settings
from app.trajectory import Trajectory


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
    assert 0 < ex5.ANSWERS.size <= 64 and 0 < ex2.ANSWERS.size <= 1024
