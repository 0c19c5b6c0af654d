"""Where a robot's lab lives: /lab/robot/<preset>/ or /lab/robot/d/<token>/ (a shared description).

Viser's client opens the websocket of its page's path without the query, so the robot must be in the
path: ``/lab/robot/?d=<token>`` (the shareable form, app.robots.share) redirects to
``/lab/robot/d/<token>/``. The relay connects to the robot lab's Viser server with that same path,
which is how a new tab's session learns its robot.

Shared below the adapters: the lab serves these addresses and the pages link to them.
"""

from app import robots
from app.robots import share
from app.services import descriptions

PREFIX = "/lab/robot"


def page_path(spec: str | dict) -> str:
    """The lab page of a preset name or of a description (its JSON, shared by token)."""
    if isinstance(spec, str):
        return f"{PREFIX}/{spec}/"
    return f"{PREFIX}/d/{share.encode(spec)}/"


def spec_at(path: str) -> str | dict:
    """What a lab path names: a preset's name or a shared description's JSON, not yet validated as a robot;
    raises DescriptionError naming the problem."""
    rest = path[len(PREFIX) :].strip("/") if path.startswith(PREFIX) else None
    if not rest:
        raise robots.DescriptionError(
            "robot", f"a preset ({PREFIX}/3R/) or a shared description ({PREFIX}/?d=...)"
        )
    parts = rest.split("/")
    if len(parts) == 2 and parts[0] == "d":
        return share.decode_json(parts[1])
    if len(parts) == 1:
        return parts[0]
    raise robots.DescriptionError("robot", f"no robot lab at {path[:80]!r}")


def description_at(path: str) -> robots.Description:
    """The robot a lab path names, from any thread: read already by the page's or websocket's route
    (app.services.descriptions), so a tab's session costs a lookup; raises DescriptionError naming the problem."""
    return descriptions.remembered(spec_at(path))
