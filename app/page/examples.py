"""'Use it from code': a curl and a Python call per exercise, for the routes of docs/api.md.

The bodies are built from the documented defaults (Robot, Trajectory, Gains,
Task), so they stay valid when a default changes.
"""

import json
import re
import threading
from collections import OrderedDict
from dataclasses import asdict, dataclass

from app.exercises import ex4
from app.exercises.rp import DEFAULT_ROBOT
from app.exercises.trajectory import DEFAULT_TRAJECTORY

# Rendered with this origin, then replaced by the request's when served (app.page.examples.served_from),
# so the snippets show this server's address even without JavaScript.
ORIGIN = "http://127.0.0.1:8000"
# What a served origin may look like: a scheme, a host name or IP (v6 in brackets), a port, a path prefix.
# The Host header is the client's to write: anything else keeps the rendered origin.
SAFE_ORIGIN = re.compile(r"https?://([A-Za-z0-9.-]+|\[[0-9A-Fa-f:.]+\])(:[0-9]{1,5})?(/[A-Za-z0-9._~/-]*)?")


def request_origin(request) -> str:
    """The address this request reached the server at (its --public-url when set), or ORIGIN."""
    settings = getattr(request.app.state, "settings", None)
    origin = (getattr(settings, "public_url", None) or str(request.base_url)).rstrip("/")
    return origin if SAFE_ORIGIN.fullmatch(origin) else ORIGIN


def served_from(page: bytes, request) -> bytes:
    """A rendered page with its examples' origin made the request's (kept: the same bytes object for
    every visitor of one address, whose compressed form app.compression finds by it)."""
    origin = request_origin(request)
    if origin == ORIGIN:
        return page
    key = (page, origin)
    with _served_lock:
        found = _served.get(key)
        if found is not None:
            _served.move_to_end(key)
            return found
    found = page.replace(ORIGIN.encode(), origin.encode())
    with _served_lock:
        _served[key] = found
        while len(_served) > SERVED_KEPT:
            _served.popitem(last=False)
    return found


SERVED_KEPT = 16  # (page, origin) pairs: a server has one or two addresses; the Host header is the client's
_served: OrderedDict[tuple[bytes, str], bytes] = OrderedDict()
_served_lock = threading.Lock()


@dataclass(frozen=True)
class Example:
    """One API call: what it does, its route and its JSON body."""

    exercise: int
    summary: str
    path: str
    body: dict

    @property
    def url(self) -> str:
        return ORIGIN + self.path

    def curl(self) -> str:
        data = json.dumps(self.body, separators=(",", ":"))
        return f"curl -s -X POST {self.url} \\\n  -H 'Content-Type: application/json' \\\n  -d '{data}'"

    def python(self) -> str:
        body = json.dumps(self.body, indent=4)
        return (
            "import json\nimport urllib.request\n\n"
            f"body = {body}\n"
            "request = urllib.request.Request(\n"
            f'    "{self.url}",\n'
            "    data=json.dumps(body).encode(),\n"
            '    headers={"Content-Type": "application/json"},\n'
            ")\n"
            "with urllib.request.urlopen(request) as response:\n"
            "    print(json.load(response))\n"
        )


def _robot() -> dict:
    return DEFAULT_ROBOT.as_dict()


def examples() -> dict[int, Example]:
    """The example call of each exercise."""
    traj = DEFAULT_TRAJECTORY.as_dict()
    task = ex4.Task()
    return {
        1: Example(
            1,
            "M, c, g, tau = M ddq + c + g and the regressor Y at one state",
            "/api/ex1/dynamics",
            {"robot": _robot(), "q": [0.5, 0.3], "dq": [0.2, -0.1], "ddq": [1.0, 0.5]},
        ),
        2: Example(
            2,
            "the momentum integral h along trajectory (1), closed form and by quadrature",
            "/api/ex2/momentum-integral",
            {"robot": _robot(), "trajectory": traj},
        ),
        3: Example(
            3,
            "the optimal velocity dq* and the momentum it produces",
            "/api/ex3/optimal-velocity",
            {"robot": _robot(), "q": [0.5, 0.3], "c": 1.0},
        ),
        4: Example(
            4,
            "the control torque of law (6) and the acceleration command (7)-(8)",
            "/api/ex4/control-torque",
            {
                "robot": _robot(),
                "gains": asdict(ex4.Gains()),
                "Fd": task.Fd,
                "xE": task.xE,
                "yE": task.yE,
                "q": [0.2, 0.4],
                "dq": [0.0, 0.0],
                "F": [0.0, 0.0],
            },
        ),
        5: Example(
            5,
            "the minimum time T* and tau2 where tau1 saturates",
            "/api/ex5/min-time",
            {
                "robot": _robot(),
                "trajectory": {key: traj[key] for key in ("a", "b", "k")},
                "tau_max1": 10.0,
            },
        ),
    }
