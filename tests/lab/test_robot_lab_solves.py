"""The robot lab's solves on a button press, through the tab's own parts (app.lab.tab, app.lab.latest_solve).

An exercise folder's newer request supersedes its older one (only the newest answer is drawn), and a
closing tab stops the admitted solve of every folder and sub-folder. Driven on a real in-process Viser
server, the solves admitted among the exercise solvers' jobs as in the running lab.
"""

import threading
import time
import types

import pytest
import viser

from app import workers
from app.lab.robot_panel import RobotLab

DEADLINE = 20.0  # s: a solve's end awaited at most


@pytest.fixture(scope="module")
def server():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


def client_of(server: viser.ViserServer):
    return types.SimpleNamespace(
        gui=server.gui, scene=server.scene, camera=types.SimpleNamespace(), flush=server.flush
    )


def built(server) -> RobotLab:
    workers.open_all()  # admitted jobs run again, as in an app started after another in this process stopped
    lab = RobotLab(client_of(server), "/lab/robot/2R/")
    lab.build()
    return lab


def until(condition, timeout: float = DEADLINE) -> bool:
    """Poll `condition` until it holds or the deadline passes."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.01)
    return condition()


def test_an_exercise_folder_s_newer_request_supersedes_its_older_one(server):
    lab = built(server)
    exercises = lab.folders[1]
    drawn: list[str] = []
    release, started = threading.Event(), threading.Event()

    def older():
        started.set()
        release.wait(DEADLINE)  # never reaches a checkpoint: it ends on its own, after the newer request
        return "older", lambda: drawn.append("older")

    def newer():
        return "newer", lambda: drawn.append("newer")

    exercises._run(exercises.equilibria_solves, older)
    assert started.wait(DEADLINE)
    exercises._run(exercises.equilibria_solves, newer)
    release.set()
    assert until(lambda: drawn == ["newer"])
    assert exercises.g_out.content == "newer" and drawn == ["newer"]
    lab.close()
