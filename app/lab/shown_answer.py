"""The one answer a lab folder shows: its status line, its played motion and the result they show.

A folder (app.lab.tab) that simulates on a button press (app.lab.latest_solve) is told, under the
tab's lock, that the newest request is in progress or was refused; both end the same way in every
such folder.
"""

from typing import Any

import viser

from app.lab.robot_playback import Playback
from app.lab.tab import Folder


class ShownAnswer(Folder):
    """A folder's status line `out`, its `playback` and the `result` they show (None: no answer)."""

    out: viser.GuiHtmlHandle
    playback: Playback
    result: Any

    def _refused(self, text: str) -> None:
        """No answer: why not in the status line, nothing charted or played."""
        self.result = None
        self.playback.clear()
        self.out.content = text

    def _progress(self, text: str) -> None:
        """The request is being solved: say so in the status line, the last answer still shown."""
        self.out.content = text
