"""The one answer a lab folder shows: its status line, its played motion and the result they show.

A folder (app.lab.tab) that simulates on a button press (app.lab.latest_solve) is told, under the
tab's lock, that the newest request is in progress or was refused; both end the same way in every
such folder, and so does its reset button: its inputs and its parts' back, no answer shown.
"""

from collections.abc import Callable
from typing import Any

import viser

from app.lab.latest_solve import LatestSolve
from app.lab.robot_playback import Playback
from app.lab.tab import Folder, tree


class ShownAnswer(Folder):
    """A folder's status line `out`, its `playback` and the `result` they show (None: no answer)."""

    out: viser.GuiHtmlHandle
    playback: Playback
    result: Any

    def __init__(self, lab, solve: Callable[[Any], Any]):
        """A folder of tab `lab` whose requests `solve` answers; its constructor then adds its controls."""
        self.lab = self.tab = lab
        self.kinds: str = lab.kinds  # the robot's joint types, "R" or "P" each
        self.result = None
        self.inputs: list[tuple[Any, Any]] = []  # (handle, default): what its reset restores
        self.solves = LatestSolve(lab, solve, self._answered, self._progress, self._refused)

    def keep(self, handle):
        """An input of the folder: its reset restores the value it has now."""
        self.inputs.append((handle, handle.value))
        return handle

    def _answered(self, request: Any, answer: Any) -> None:
        """Show the newest request's answer."""
        raise NotImplementedError

    def _refused(self, text: str) -> None:
        """No answer: why not in the status line, nothing charted or played."""
        self.result = None
        self.playback.clear()
        self.out.content = text

    def _progress(self, text: str) -> None:
        """The request is being solved: say so in the status line, the last answer still shown."""
        self.out.content = text

    def stop(self) -> None:
        """Supersede every request so far (stopping the admitted solve)."""
        self.solves.stop()

    def clear(self) -> None:
        """Its inputs back to their defaults, no answer shown."""
        for handle, default in self.inputs:
            if handle.value != default:
                handle.value = default
        self._refused("")

    def reset(self) -> None:
        """The folder's reset button: it and its parts cleared, their solves stopped."""
        folders = tree([self])
        for folder in folders:
            folder.stop()
        with self.lab.lock:
            if self.lab.closed:
                return
            for folder in folders:
                folder.clear()
