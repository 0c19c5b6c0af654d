"""Hostile answers: refused or judged "not equivalent", nothing executed, the server lives on,
runaway simplifications are stopped, and no judging process outlives its server."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app import ROOT
from app.check.vocabulary import parse
from app.grammar.parser import MAX_LENGTH, AnswerSyntaxError
from app.quantities import quantities
from app.steps import text
from tests.conftest import LiveServer

MARKER = Path(f"/tmp/rplab-pwned-{uuid.uuid4().hex}")

HOSTILE = [
    f"__import__('pathlib').Path('{MARKER}').touch()",
    "__import__",
    "().__class__.__bases__[0].__subclasses__()",
    "q1.__class__",
    "q1.__dict__",
    "lambda: 0",
    "lambda",
    "exec",
    f"exec(\"open('{MARKER}', 'w')\")",
    "eval(q1)",
    "open(q1)",
    "getattr(q1, q2)",
    "import os",
    "Symbol(q1)",
    "Integer(9)**9**9",
    "9^9^9^9",
    "9**9**9**9",
    "2^2^2^2^2^2",
    "10^64^64",
    "(10^30*q1)^64",
    "((((q1+1)^64)^64)^64)^64",
    "exp(exp(exp(exp(100))))",
    "q1^q1^q1^q1^q1^q1^q1^q1",
    "(" * 1000 + "q1" + ")" * 1000,
    "-" * 5000 + "q1",
    "sin(" * 300 + "q1" + ")" * 300,
    "q1+" * 33_333 + "q1",  # 100k characters
    "q1" * 50_000,
    "9" * 100_000,
    "1" + "0" * 40,
    "x" * 2000,
    "",
    "   \n\t ",
    "\x00",
    "q\u200b1",  # zero-width space
    "\uff51\uff11",  # fullwidth q1
    "\U0001d45e1",  # mathematical italic q
    "q1\u0301",  # combining accent
    "\u2212q1",  # unicode minus
    "\ud800",  # lone surrogate
    "\u202eq1",  # right-to-left override
    "1/0",
    "0^-1",
    "tan(pi/2)",
    "sqrt(-1)*m2",
    "q1;q2",
    "q1 # comment",
    "`q1`",
    "{q1}",
    "[q1]",
    "q1 if q2 else q1",
]


def descendants(pid: int) -> set[int]:
    """Every live process below pid, from /proc (children of children included)."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def wait_gone(pids: set[int], timeout: float = 15.0) -> set[int]:
    """The pids still alive after waiting up to timeout (bounded wait, not a timing assertion)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        left = {p for p in pids if alive(p)}
        if not left:
            return left
        time.sleep(0.1)
    return {p for p in pids if alive(p)}


def runaway_answer() -> str:
    """M11 times X^48 / (expanded X^2)^24: numerically right, and expand() of it never ends."""
    x = sum(sp.symbols("l2 dc1 q2 I1 I2 m1", positive=True)[:5], sp.Symbol("m1", positive=True))
    m11 = text(quantities()["M11"].expr)
    return f"({m11})*(({text(x)})^2)^24/({text(sp.expand(x**2))})^24"


@pytest.fixture(scope="module")
def server():
    live = LiveServer(lab=False)
    yield live
    live.stop()


def post(server, answer: object, quantity: str = "M11", exercise: int = 1) -> httpx.Response:
    # json.dumps escapes to ASCII, so that even a lone surrogate travels as valid JSON (\\ud800).
    body = json.dumps({"exercise": exercise, "quantity": quantity, "answer": answer})
    return httpx.post(
        server.url + "/api/check", content=body, headers={"Content-Type": "application/json"}, timeout=30
    )


# --- in-process: the parser never raises anything but its own error --------------------------------


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.one_of(
        st.text(max_size=60),
        st.lists(
            st.sampled_from(
                [
                    "q1",
                    "q2",
                    "s1",
                    "c1",
                    "pi",
                    "sin",
                    "sqrt",
                    "exp",
                    "(",
                    ")",
                    "+",
                    "-",
                    "*",
                    "/",
                    "^",
                    "**",
                    "0",
                    "9",
                    "0.5",
                    "64",
                    ".",
                    " ",
                    "x",
                    "__",
                    "9^9",
                ]
            ),
            max_size=40,
        ).map("".join),
    )
)
def test_the_parser_only_returns_an_expression_or_its_own_error(answer: str) -> None:
    try:
        expr = parse(answer)
    except AnswerSyntaxError as exc:  # either outcome is right here, so not pytest.raises
        assert 1 <= exc.column <= len(answer) + 1 or exc.rule == "max_length"  # noqa: PT017
        return
    assert isinstance(expr, sp.Basic)
    assert not expr.has(sp.zoo, sp.nan)


def test_long_inputs_are_refused_before_tokenizing() -> None:
    with pytest.raises(AnswerSyntaxError) as info:
        parse("q1+" * MAX_LENGTH)
    assert info.value.rule == "max_length"


# --- through a real server process ---------------------------------------------------------------


@pytest.mark.live
@pytest.mark.timeout(180)
def test_hostile_texts_are_refused_and_nothing_runs(server) -> None:
    for answer in HOSTILE:
        r = post(server, answer)
        assert r.status_code in (200, 422), (answer[:60], r.status_code, r.text[:300])
        body = r.json()
        if r.status_code == 200:
            assert body["correct"] is False, (answer[:60], body)
        else:
            assert body["detail"][0]["loc"][-1] == "answer"
        assert httpx.get(server.url + "/api/health", timeout=5).status_code == 200
    assert not MARKER.exists()
    assert "Traceback" not in server.log()


@pytest.mark.live
@pytest.mark.timeout(120)
def test_a_runaway_simplification_is_stopped_and_the_worker_replaced(server) -> None:
    r = post(server, runaway_answer())
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["correct"] is True  # the numeric test agrees at every point
    assert body["decided_by"] == "numeric"
    assert body["checks"]["symbolic"]["result"] == "stopped"
    # The killed worker is replaced: the next checks are judged in full.
    again = post(server, "I1 + I2 + m1*dc1^2 + m2*(l1^2 + q2^2)")
    assert again.json()["decided_by"] == "symbolic"


@pytest.mark.live
@pytest.mark.timeout(120)
def test_concurrent_hostile_requests_are_all_answered(server) -> None:
    answers = [runaway_answer(), "9^9^9^9", "m2*q2^2", "-(I1 + I2 + m1*dc1^2 + m2*(l1^2 + q2^2))"] * 2
    with ThreadPoolExecutor(max_workers=len(answers)) as executor:
        responses = list(executor.map(lambda a: post(server, a), answers))
    assert all(r.status_code in (200, 422, 503) for r in responses), [r.text[:200] for r in responses]
    assert any(r.status_code == 200 for r in responses)
    assert httpx.get(server.url + "/api/health", timeout=5).status_code == 200


@pytest.mark.live
@pytest.mark.timeout(120)
def test_no_judging_process_outlives_a_stopped_server() -> None:
    live = LiveServer(lab=False)
    try:
        assert post(live, "m2").json()["correct"] is False
        children = descendants(live.process.pid)
        assert children, "the check ran in worker processes"
    finally:
        live.stop()
    assert wait_gone(children) == set()


@pytest.mark.timeout(120)
def test_no_judging_process_outlives_a_killed_server() -> None:
    """SIGKILL skips every exit handler: the workers must notice by themselves."""
    script = textwrap.dedent(
        """
        import sys, time
        from app.check import check
        if __name__ == "__main__":
            print(check(1, "M22", "m2")["correct"], flush=True)
            time.sleep(60)
        """
    )
    process = subprocess.Popen(
        [sys.executable, "-c", script], cwd=ROOT, stdout=subprocess.PIPE, text=True, env={**os.environ}
    )
    try:
        assert process.stdout.readline().strip() == "True"
        children = descendants(process.pid)
        assert children
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    assert wait_gone(children) == set()
