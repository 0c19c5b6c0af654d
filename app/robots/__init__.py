"""Any serial robot of the course, given as a DH table (docs/api.md, "Robots").

- description.py: the validated description type (DH rows, links, gravity, tool, values, units);
- presets.py: the course's robots, including this exam's RP robot;
- trig.py: canonical polynomials in the joints' sines and cosines;
- derivation.py: the named steps of the Lagrangian model of any description;
- parametrization.py: the minimal dynamic coefficients a and the regressor Y;
- numeric.py: the model compiled once to vectorized numpy functions, and one state's on floats
  (straight_line.py);
- newton_euler.py: the same numbers by Newton-Euler in numpy, for robots too large to derive (their
  kinematics; their dynamics by Pinocchio, pinocchio_chain.py);
- skeleton.py: frame origins, joint axes, centres of mass and tool at one q (for figures);
- share.py: a description as a URL token, for links that survive restarts;
- definiteness.py: whether M(q) is positive definite everywhere (exact where M is polynomial in the
  joints' sines, cosines and d, within a budget; else sampled, and the verdict says so);
- intervals.py: rigorous interval bounds of polynomials on boxes (for definiteness.py).
"""

import dataclasses
import hashlib
import json
import threading
from collections import OrderedDict
from collections.abc import Callable

from app import cache
from app.robots import backend
from app.robots.definiteness import NotPositiveDefinite, Verdict, definiteness
from app.robots.derivation import HEAVY_COST, Intractable, RobotModel, derive
from app.robots.derivation import cost as derivation_cost
from app.robots.description import Description, DescriptionError
from app.robots.newton_euler import NewtonEulerRobot
from app.robots.numeric import CompiledRobot, compile_model, from_code
from app.robots.presets import EXAM, PRESETS, catalogue, preset
from app.robots.reader import check_values, describe
from app.robots.skeleton import Skeleton, skeleton

__all__ = [
    "EXAM",
    "PRESETS",
    "CompiledRobot",
    "Description",
    "DescriptionError",
    "Intractable",
    "NotPositiveDefinite",
    "RobotModel",
    "Skeleton",
    "Verdict",
    "catalogue",
    "compiled",
    "describe",
    "dynamics",
    "model",
    "preset",
    "robot",
    "skeleton",
]


def robot(spec: str | dict) -> Description:
    """A preset by name, or a description given as JSON."""
    if isinstance(spec, str):
        if spec not in PRESETS:
            raise DescriptionError("robot", f"unknown preset {spec[:40]!r}; presets: {', '.join(PRESETS)}")
        return describe(preset(spec))
    return describe(spec)


class _Memo:
    """A small LRU memory of derived models and compiled functions, keyed by the description's hash."""

    def __init__(self, size: int = 64):
        self.size, self.lock = size, threading.Lock()
        self.items: OrderedDict[str, object] = OrderedDict()

    def get(self, key: str, make):
        with self.lock:
            if key in self.items:
                self.items.move_to_end(key)
                return self.items[key]
        value = make()
        self.put(key, value)
        return value

    def put(self, key: str, value) -> None:
        with self.lock:
            self.items[key] = value
            self.items.move_to_end(key)
            while len(self.items) > self.size:
                self.items.popitem(last=False)

    def peek(self, key: str):
        """The value kept under key (None if none), without making it the newest."""
        with self.lock:
            return self.items.get(key)


_models, _compiled, _dynamics = _Memo(), _Memo(), _Memo()
# Keyed by what a client sends (a shape; a shape and its values): bounded, so a client who sends new
# robots or new numbers without end cannot grow the process; a forgotten entry is found again (from disk).
_why_not_derivable = _Memo(4096)  # key -> the Intractable message, once found


def model(description: Description) -> RobotModel:
    """The derived model of a description: from memory, else from the disk cache, else derived."""
    return _models.get(
        description.key, lambda: cache.cached(f"robot-{description.key}", lambda: _derived(description))
    )


def _derived(description: Description) -> RobotModel:
    """The derivation with M, c, g, tau and the tool made as sympy: what every user of a stored model
    reads, the checker's table on the event loop too; made where the derivation runs (a worker) and
    stored with it. The other steps are made when a page or the model route shows them."""
    derived = derive(description)
    _ = derived.M, derived.c, derived.g, derived.tau, derived.tool
    return derived


def remember(description: Description, derived: RobotModel, verdict: Verdict) -> None:
    """Keep a model derived, and found positive definite at the description's values, elsewhere (a
    worker process) in this process's memory."""
    _models.get(description.key, lambda: derived)
    _definite.put(values_key(description), verdict)


_definite = _Memo(4096)  # values_key -> the verdict of a M(q) found positive definite


def values_key(description: Description) -> str:
    """The description's shape and its values: what M(q)'s definiteness depends on."""
    blob = json.dumps([description.key, sorted(description.values.items())], separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def check_definite(description: Description, M, q) -> Verdict:
    """The verdict that M(q) (the symbolic M of `description`'s shape) is positive definite at the
    description's values; raises NotPositiveDefinite naming a configuration where it is not.

    Symbolic work (app.robots.definiteness), so it runs where the derivation does, in a worker process.
    """
    key = values_key(description)
    if (known := _definite.peek(key)) is not None:
        return known
    # Kept on disk like the model: the next process's first request for this robot costs no search.
    verdict = cache.cached(f"definiteness-{key}", lambda: definiteness(description, M, q))
    if verdict.problem is not None:
        raise NotPositiveDefinite(verdict.shown)
    _definite.put(key, verdict)
    return verdict


def definite_known(description: Description) -> bool:
    """Whether this process already found M(q) positive definite at the description's values."""
    return _definite.peek(values_key(description)) is not None


def verdict(description: Description) -> Verdict | None:
    """How this process found M(q) positive definite at the description's values (None: not yet)."""
    return _definite.peek(values_key(description))


def with_values(description: Description, overrides: dict[str, float] | None) -> Description:
    """The same robot at other values of its parameter names (the shape, so the derived model, is
    the same); raises DescriptionError naming `values.<name>` for an unknown name or a bad number."""
    if not overrides:
        return description
    values = {symbol.name: value for symbol, value in description.numeric_values(overrides).items()}
    source = {**description.source, "parameters": values}
    return dataclasses.replace(description, values=values, source=source)


def checked_values(description: Description, overrides: dict[str, float] | None) -> Description:
    """`with_values`, checked as the description's own values are (masses > 0, physical inertias,
    M(q) positive definite where Newton-Euler samples it); a refusal names `values.<name>`."""
    changed = with_values(description, overrides)
    if changed is description:
        return changed
    try:
        check_values(changed)
    except DescriptionError as error:
        raise DescriptionError(
            f"values.{culprit(description, error.field, overrides or {})}",
            f"{error.rule} (with the values given, at {error.field})",
        ) from None
    return changed


def culprit(description: Description, field: str, overrides: dict[str, float]) -> str:
    """The overridden name to blame for a refusal at `field` (links[1].mass, links[0].inertia, links)."""
    names = list(overrides)
    if field.startswith("friction[") and "]" in field:
        pair = description.friction[int(field[9 : field.index("]")])]
        used = {s.name for e in pair for s in e.free_symbols}
        names = [n for n in names if n in used] or names
    elif field.startswith("payloads[") and "]" in field:
        payload = description.payloads[int(field[9 : field.index("]")])]
        used = {s.name for e in (payload.mass, *payload.at) for s in e.free_symbols}
        names = [n for n in names if n in used] or names
    elif field.startswith("links[") and "]" in field:
        link = description.links[int(field[6 : field.index("]")])]
        part = field.split(".")[1] if "." in field else ""
        entries = {"mass": [link.mass], "inertia": list(link.inertia)}.get(
            part, [link.mass, *link.com, *link.inertia]
        )
        used = {s.name for e in entries for s in e.free_symbols}
        names = [n for n in names if n in used] or names
    dynamic = [n for n in names if n in description.dynamic_names]
    return (dynamic or names)[0]


def in_memory(description: Description) -> bool:
    """Whether the description's model is derived in this process already."""
    return description.key in _models.items


def known_intractable(description: Description) -> str | None:
    """Why this process already found the description too large to derive; None if it did not."""
    return _why_not_derivable.peek(description.key)


def on_disk(description: Description) -> bool:
    """Whether the description's model is in the disk cache already."""
    return cache.stored(f"robot-{description.key}")


def compiled(description: Description) -> CompiledRobot:
    """The model compiled to numpy, once per robot and process (the compiling by `compile_elsewhere`
    when a server set it: a worker process, so the server's GIL is never held by compile())."""

    def make() -> CompiledRobot:
        m = model(description)
        if compile_elsewhere is not None:
            return from_code(compile_elsewhere(m))
        return compile_model(m, m.tool)

    return _compiled.get(description.key, make)


compile_elsewhere: Callable[[RobotModel], dict] | None = None  # model -> numeric.compiled_code's result


def dynamics(description: Description) -> CompiledRobot | backend.Routed | NewtonEulerRobot:
    """The numeric model the exercise solvers use: compiled from the derivation (with the quantities
    Pinocchio computes faster routed to it, app.robots.backend), else Pinocchio's and Newton-Euler's.

    All have one interface (M, c, g, tau of states and parameter values); the verdict is kept, so a
    robot too large to derive is tried symbolically once per process.
    """

    def make() -> CompiledRobot | backend.Routed | NewtonEulerRobot:
        if description.absolute:
            return absolute_dynamics(description)
        stored = in_memory(description) or (cache.enabled() and on_disk(description))
        if heavy(description) and not stored:
            _why_not_derivable.put(description.key, HEAVY_REASON)
            return NewtonEulerRobot(description)
        try:
            return backend.routed(compiled(description), NewtonEulerRobot(description))
        except Intractable as error:
            _why_not_derivable.put(description.key, str(error))
            return NewtonEulerRobot(description)

    return _dynamics.get(description.key, make)


def absolute_dynamics(description: Description) -> CompiledRobot:
    """A planar arm in absolute link angles: its compiled model only (Pinocchio's chain reads the DH
    joint variables), derived whatever its cost estimate, as any planar arm of the course derives in
    seconds."""
    try:
        return compiled(description)
    except Intractable as error:
        raise DescriptionError(
            "coordinates", f"'absolute' link angles need the symbolic model: {error}"
        ) from None


HEAVY_REASON = (
    "this robot's derivation is estimated too costly to run on request (its links' entries have many "
    "terms); its numbers come from Newton-Euler, and POST /api/robots/model derives it in its own lane"
)


def heavy(description: Description) -> bool:
    """Whether the derivation is estimated costly: a request that needs only numbers gets Newton-Euler's."""
    return derivation_cost(description) > HEAVY_COST


def derivable(description: Description) -> bool:
    """Whether the robot has a symbolic model (its numeric model is not Newton-Euler's)."""
    return not isinstance(dynamics(description), NewtonEulerRobot)
