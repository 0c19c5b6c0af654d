"""A folder's solve on press of a button: admitted among the exercise solvers' jobs, newest request wins.

A long simulation takes seconds of CPU, so it runs as the routes' do: admitted among the exercise
solvers' jobs with their time limit (app.robots.exercises.budget), never on the tab's callbacks, which
stay free for the other controls. A folder has at most one solve admitted; a newer request stops it
and follows it, and only the newest request's answer is shown.
"""

import html
import threading
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any

import numpy as np

from app import robots
from app.robots.exercises.budget import SOLVE_SECONDS, SOLVING
from app.robots.field_error import FieldError
from app.workers import Busy, Stopped, TimeLimit, WorkerFailed

# What a solver refuses with a sentence the student can act on (anything else is a bug, shown by name);
# a typed motion's worker stopped at its limit, or lost, says so too.
EXPECTED = (FieldError, robots.DescriptionError, np.linalg.LinAlgError, ValueError, TimeLimit, WorkerFailed)


def note(text: str, warn: bool = False) -> str:
    """A status line of a folder (a warning boxed in amber)."""
    style = "background:#fff3cd;color:#664d03;border:1px solid #e0c36a;padding:4px 6px;" if warn else ""
    return f"<div role='status' style='font-size:0.85em;{style}'>{text}</div>"


def warning(error: BaseException) -> str:
    return note("⚠ " + html.escape(str(error)), warn=True)


class LatestSolve:
    """Runs solve(request) off the tab's callbacks, then show(request, answer), or refuse(text) why not.

    `say` (progress), `refuse` and `show` run under the lab's lock, and only while the lab is open and
    the request is the newest one.
    """

    def __init__(
        self,
        lab,
        solve: Callable[[Any], Any],
        show: Callable[[Any, Any], None],
        say: Callable[[str], None],
        refuse: Callable[[str], None],
    ):
        self.lab, self._solve, self._show, self._say, self._refuse = lab, solve, show, say, refuse
        self._jobs = threading.Lock()  # guards the three below
        self._latest = 0  # the newest request's number: only its answer is shown
        self._stop: threading.Event | None = None  # the admitted solve's, if one is admitted
        self._next: tuple[int, Any] | None = None  # the request that follows it, once it has stopped

    def request(self, make: Callable[[], Any], working: str = "simulating…") -> None:
        """Ask for a solve of the inputs as `make()` reads them now; it supersedes any older request."""
        ticket = self.stop()
        try:
            request = make()
        except EXPECTED as error:
            self._tell(ticket, self._refuse, warning(error))
            return
        self._tell(ticket, self._say, note(working))
        with self._jobs:
            if ticket != self._latest:
                return  # a newer request came meanwhile
            if self._stop is not None:  # the older solve ends at its next step; this one follows
                self._next = (ticket, request)
                return
            stop = self._stop = threading.Event()
        self._submit(ticket, request, stop)

    def stop(self) -> int:
        """Supersede every request so far (stopping the admitted solve); the number of the next."""
        with self._jobs:
            self._latest += 1
            self._next = None
            if self._stop is not None:
                self._stop.set()
            return self._latest

    def _submit(self, ticket: int, request: Any, stop: threading.Event) -> None:
        try:
            future = SOLVING.submit(self._solve, request, time_limit=SOLVE_SECONDS, stop=stop)
        except Busy as error:
            self._ended()
            self._tell(ticket, self._refuse, warning(error))
            return
        future.add_done_callback(lambda done: self._done(ticket, request, done))

    def _ended(self) -> None:
        """The admitted solve is over: admit the request that superseded it, if any."""
        with self._jobs:
            following, self._next = self._next, None
            stop = self._stop = threading.Event() if following is not None else None
        if following is not None:
            self._submit(*following, stop)

    def _done(self, ticket: int, request: Any, done: Future) -> None:
        """In the admission's thread: show the answer (if still the newest request), then the next."""
        self._ended()
        try:
            answer = done.result()
        except Stopped:
            return  # superseded: the newer request answers
        except (*EXPECTED, Busy) as error:
            self._tell(ticket, self._refuse, warning(error))
            return
        except Exception as error:  # a solver bug must not crash the tab
            bug = note(f"⚠ could not be computed ({html.escape(type(error).__name__)})", warn=True)
            self._tell(ticket, self._refuse, bug)
            return
        with self.lab.lock:
            if not self.lab.closed and ticket == self._latest:
                self._show(request, answer)

    def _tell(self, ticket: int, to: Callable[[str], None], text: str) -> None:
        with self.lab.lock:
            if not self.lab.closed and ticket == self._latest:
                to(text)
