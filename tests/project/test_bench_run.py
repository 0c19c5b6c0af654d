"""`make bench` goes on when a figure fails: the failure is one row of the report, the next figure runs."""

import contextlib
import json
import sys
import types

from bench import __main__ as bench
from bench.timing import figure


def _module(name: str, run) -> types.ModuleType:
    module = types.ModuleType(f"bench.{name}")
    module.run = run
    return module


def test_a_figure_that_fails_is_reported_and_the_run_goes_on(tmp_path, monkeypatch, capsys):
    def broken(quick: bool = False):  # noqa: ARG001 - a figure's signature
        raise RuntimeError("a server slow to stop")

    def fine(quick: bool = False):  # noqa: ARG001 - a figure's signature
        return [figure("fine figure", 1.0, "ms", "<= 2 ms", True)]

    monkeypatch.setattr(bench, "FIGURES", [_module("broken", broken), _module("fine", fine)])
    report = tmp_path / "report.json"
    monkeypatch.setattr(sys, "argv", ["bench", "--quick", "--json", str(report)])
    bench.main()
    rows = json.loads(report.read_text())["figures"]
    assert [r["figure"] for r in rows] == ["broken: FAILED", "fine figure"]
    assert rows[0]["met"] is False and "a server slow to stop" in rows[0]["target"]
    assert "fine figure" in capsys.readouterr().out


def test_a_figure_compares_with_the_previous_run_not_with_this_runs_first_figures(tmp_path, monkeypatch):
    from bench import startup

    report = tmp_path / "report.json"
    previous_run = {"when": "earlier", "figures": [figure("5. start-up", 9.0, "s", "<= 2.5 s", False)]}
    report.write_text(json.dumps(previous_run))
    monkeypatch.setattr(startup, "PREVIOUS", report)
    seen = []

    def first(quick: bool = False):  # noqa: ARG001 - a figure's signature
        return [figure("first figure", 1.0, "ms", "<= 2 ms", True)]

    def start_up(quick: bool = False):  # noqa: ARG001 - a figure's signature
        seen.append(startup.previous("5. start-up"))
        return [figure("5. start-up", 1.5, "s", "<= 2.5 s", True)]

    monkeypatch.setattr(bench, "FIGURES", [_module("first", first), _module("startup", start_up)])
    monkeypatch.setattr(sys, "argv", ["bench", "--quick", "--json", str(report)])
    bench.main()
    assert seen == [{"baseline": "previous run (earlier)", "baseline_value": 9.0}]
    assert [r["figure"] for r in json.loads(report.read_text())["figures"]] == ["first figure", "5. start-up"]


def test_only_runs_the_named_figures(tmp_path, monkeypatch):
    ran = []

    def named(name: str):
        def run(quick: bool = False):  # noqa: ARG001 - a figure's signature
            ran.append(name)
            return [figure(f"{name} figure", 1.0, "ms", "<= 2 ms", True)]

        return _module(name, run)

    monkeypatch.setattr(bench, "FIGURES", [named("first"), named("robots"), named("last")])
    report = tmp_path / "report.json"
    monkeypatch.setattr(sys, "argv", ["bench", "--only", "robots", "--json", str(report)])
    bench.main()
    assert ran == ["robots"]
    assert [r["figure"] for r in json.loads(report.read_text())["figures"]] == ["robots figure"]


STUBBORN = """
import os, signal, subprocess, sys, time
signal.signal(signal.SIGTERM, signal.SIG_IGN)
child = subprocess.Popen([sys.executable, "-c", "import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); time.sleep(600)"])
print(child.pid, flush=True)
time.sleep(600)
"""


def test_a_server_slow_to_stop_is_killed_with_its_workers_and_nothing_raises():
    """A server that ignores SIGTERM (and its forked worker) is killed after the grace; stop() returns."""
    import os
    import subprocess
    import time

    from bench.processes import stop

    proc = subprocess.Popen(
        [sys.executable, "-c", STUBBORN], stdout=subprocess.PIPE, text=True, start_new_session=True
    )
    child = int(proc.stdout.readline())  # the worker is running once its pid is printed
    try:
        stop(proc, grace=0.5)
        assert proc.returncode == -9
        # the worker is gone too: SIGKILL went to the whole group (poll its pid, with a deadline)
        deadline = time.monotonic() + 10
        while not _gone(child):
            assert time.monotonic() < deadline, "the worker outlived stop()"
            time.sleep(0.01)
    finally:
        for pid in (proc.pid, child):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, 9)
        proc.stdout.close()


def _gone(pid: int) -> bool:
    """Whether the process ended (reaped, or a zombie its new parent has not reaped yet)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


def test_a_failing_part_of_figure_7_leaves_its_other_rows(monkeypatch):
    """The tau and M rows failing (say, Pinocchio refusing a model) still leave the cold derivations and
    the regulation's rows, and say why."""
    from bench import robots

    def broken(quick: bool):  # noqa: ARG001 - the signature of the figure part it replaces
        raise ValueError("no such joint model")

    monkeypatch.setattr(robots, "cold_derivation", lambda _name: {"seconds": 0.5, "planar": True, "n": 2})
    monkeypatch.setattr(robots, "torque_rows", broken)
    monkeypatch.setattr(robots, "simulation_rows", lambda _quick: [figure("7. 20 s", 0.1, "s", "-", None)])
    monkeypatch.setattr(robots, "cold_compiled_tau", lambda: figure("7. tau compiled", 9.0, "s", "-", None))
    rows = robots.run(quick=True)
    names = [r["figure"] for r in rows]
    assert names[-3:] == ["7. tau and M beside Pinocchio: FAILED", "7. tau compiled", "7. 20 s"]
    assert sum(name.startswith("7. cold derivation") for name in names) == 5 + 2  # quick presets, 5R, 6R
    assert "no such joint model" in rows[-3]["target"]
