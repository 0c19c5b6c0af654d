"""The robot lab's solves on a button press, through the tab's own parts (app.lab.tab, app.lab.latest_solve).

An exercise folder's newer request supersedes its older one (only the newest answer is drawn), and a
closing tab stops the admitted solves of every folder's parts (the tab's tree of folders). Driven on a real in-process Viser
server, the solves admitted among the exercise solvers' jobs as in the running lab.
"""

import threading
import time

import pytest

from app import workers
from app.lab.robot_panel import RobotLab
from app.lab.tab import tree
from app.workers import Stopped, checkpoint
from tests.lab.in_process import client_of

DEADLINE = 20.0  # s: a solve's end awaited at most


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


# Each sub-folder's solves, as the tab holds them: the exercise folder's parts, then the Control folder's.
PARTS = {
    "Regulator": lambda lab: lab.folders[1].parts[0].solves,
    "Redundancy's circle": lambda lab: lab.folders[1].parts[1].solves,
    "Redundancy's self-motion": lambda lab: lab.folders[1].parts[1].moves,
    "Collision": lambda lab: lab.folders[2].parts[0].solves,
    "ContactFolder": lambda lab: lab.folders[2].parts[1].solves,
    "ElasticFolder": lambda lab: lab.folders[2].parts[2].solves,
}


def test_the_sub_folders_are_the_parts_of_their_folders_in_the_tab_s_tree(server):
    lab = built(server)
    model, exercises, control = lab.folders
    assert [type(f).__name__ for f in exercises.parts] == ["Regulator", "Redundancy"]
    assert [type(f).__name__ for f in control.parts] == ["Collision", "ContactFolder", "ElasticFolder"]
    assert tree(lab.folders) == [model, exercises, *exercises.parts, control, *control.parts]
    # every folder of the tree is snapshotted; only the model's sliders are the tab's controls
    assert lab.snapshot()["values"] == model.values()
    lab.close()


@pytest.mark.parametrize("part", PARTS)
def test_a_closing_tab_stops_a_sub_folder_s_admitted_solve(server, part):
    lab = built(server)
    solves = PARTS[part](lab)
    running, stopped = threading.Event(), threading.Event()

    def spin(_request):
        running.set()
        end = time.monotonic() + DEADLINE
        while time.monotonic() < end:
            try:
                checkpoint()
            except Stopped:
                stopped.set()
                raise
            time.sleep(0.005)

    solves._solve = spin  # the folder's solver, spinning until it is stopped
    solves.request(lambda: None)
    assert running.wait(DEADLINE)
    lab.close()
    assert stopped.wait(DEADLINE)


def test_a_folder_s_reset_button_resets_its_parts_and_no_other_folder(server):
    lab = built(server)
    regulator = lab.folders[1].parts[0]
    control = lab.folders[2]
    collision, _, elastic = control.parts
    defaults = control.T.value, collision.threshold.value, elastic.K.value, regulator.duration.value
    control.T.value, collision.threshold.value, elastic.K.value = 2.0, 7.5, 42.0
    regulator.duration.value = 3.0
    collision.out.content = elastic.out.content = "an older answer"
    control.reset()
    assert (control.T.value, collision.threshold.value, elastic.K.value) == defaults[:3]
    assert collision.out.content == elastic.out.content == ""
    assert regulator.duration.value == 3.0  # another folder's reset is its own
    regulator.reset()
    assert regulator.duration.value == defaults[3]
    lab.close()
