"""tau of many states by recursive Newton-Euler printed for the robot as straight-line scalar code and
compiled by numba, the states split over the cores.

Why: a batch's tau of a robot routed to Pinocchio (5 joints or more, or beyond the derivation) was
its rneaInParallel, which rplab could only tie, and the same algorithm printed as numpy rows
(app.robots.crba's way) costs a numpy call per operation, more than that C++ call. Traced once per pattern of the robot's 0s and ±1s (app.robots.crba's tracer: a product
by 0 dropped, by 1 taken as it is), the algorithm is a few hundred scalar operations per state, which
numba compiles into one loop over the states (`prange`); the other numbers are computed once per
parameter values and read by that loop.

Compiling takes seconds, so it never happens in a request: the BUILD_AFTER-th batch of BUILD_FROM
states or more of a pattern writes the
printed module into the model cache's folder (numba's `cache=True` needs its source in a real file),
compiles it in a subprocess (which leaves numba's cache beside it) and loads that in a thread; until
then, and wherever numba is missing or failed, the batch stays Pinocchio's (None here). numba is
imported only there, never at start-up.

The algorithm, in each link's own DH frame i (R_i = Rot_z(theta) Rot_x(alpha), r_i = (a, d sin alpha,
d cos alpha) the origin of frame i from frame i-1's, in frame i): omega_i = R_i^T (omega_{i-1} + z dq)
(a revolute joint), the origin's acceleration a_i = R_i^T a_{i-1} + domega_i x r_i + omega_i x (omega_i
x r_i) from a_0 = -g; each link's force and moment about its origin from its mass m, first moment
h = m c and rotational inertia about the origin; inwards, f_i = F_i + R_{i+1} f_{i+1} and the moment
about o_{i-1}, where joint i is, n_i = N_i + R_{i+1} n_{i+1} + r_i x f_i; tau_i the joint's axis
(0, sin alpha, cos alpha) in frame i dotted with n_i (with f_i at a prismatic joint).
"""

import hashlib
import importlib.util
import logging
import os
import subprocess
import sys
import tempfile
import threading
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from app import cache
from app.robots.crba import Trace, Value, Vector
from app.robots.description import Description, rigid_bodies, value_at

log = logging.getLogger(__name__)

# The numbers, in this order: per joint cos alpha, sin alpha, cos theta, sin theta, d, a (6 each; a
# revolute joint's theta is added to its q in the loop); gravity in frame 0 (3); per link its mass,
# first moment m c (3) and rotational inertia about its frame's origin, xx yy zz xy xz yz (6).
JOINT, GRAVITY, LINK = 6, 3, 10
KERNELS = 16  # patterns compiled per process: each costs a compile of seconds, so a stream of new
# robots cannot keep a core compiling
BUILD_FROM = 100  # states: a smaller batch starts no build (rneaInParallel takes it in microseconds)
# large batches of one pattern before its build starts: a robot asked for once (a visitor trying a
# description, a fuzzer's) does not cost seconds of a core
BUILD_AFTER = 3
ASKED_KEPT = 4096  # patterns whose batches are counted


def numbers(
    description: Description, values: dict[str, float] | None = None
) -> tuple[list[float], list[float]]:
    """(the numbers the program takes, each joint's DH theta) of a description at the values."""
    subs = description.numeric_values(values)
    out: list[float] = []
    theta = []
    for joint in description.joints:
        th, d, a, alpha = (value_at(e, subs) for e in (joint.theta, joint.d, joint.a, joint.alpha))
        out += [np.cos(alpha), np.sin(alpha), np.cos(th), np.sin(th), d, a]
        theta.append(th)
    rotation = np.array([[value_at(e, subs) for e in row] for row in description.base_rotation.tolist()])
    out += (rotation.T @ np.array([value_at(e, subs) for e in description.gravity])).tolist()
    for mass, com, inertia in rigid_bodies(description, subs):
        about_origin = inertia + mass * (com @ com * np.eye(3) - np.outer(com, com))
        (xx, xy, xz), (_, yy, yz), (_, _, zz) = about_origin
        out += [mass, *(mass * com), xx, yy, zz, xy, xz, yz]
    return [float(x) for x in out], [float(x) for x in theta]


def _rotated_back(t: Trace, ca: Value, sa: Value, c: Value, s: Value, v: Vector) -> Vector:
    """R^T v for R = Rot_z(theta) Rot_x(alpha): v of frame i-1 in frame i."""
    u = t.sub(t.mul(c, v[1]), t.mul(s, v[0]))
    x = t.add(t.mul(c, v[0]), t.mul(s, v[1]))
    return (x, t.add(t.mul(ca, u), t.mul(sa, v[2])), t.sub(t.mul(ca, v[2]), t.mul(sa, u)))


def _rotated(t: Trace, ca: Value, sa: Value, c: Value, s: Value, v: Vector) -> Vector:
    """R v for R = Rot_z(theta) Rot_x(alpha): v of frame i in frame i-1."""
    wy, wz = t.sub(t.mul(ca, v[1]), t.mul(sa, v[2])), t.add(t.mul(sa, v[1]), t.mul(ca, v[2]))
    return (t.sub(t.mul(c, v[0]), t.mul(s, wy)), t.add(t.mul(s, v[0]), t.mul(c, wy)), wz)


def _inertia_times(t: Trace, I: Sequence[Value], w: Vector) -> Vector:
    """I w for I's entries xx yy zz xy xz yz."""
    xx, yy, zz, xy, xz, yz = I
    return (t.dot((xx, xy, xz), w), t.dot((xy, yy, yz), w), t.dot((xz, yz, zz), w))


def trace(types: str, given: Sequence[float]) -> tuple[Trace, list[Value]]:
    """The tracer after Newton-Euler of joints of these types with the 0s and ±1s of `given`, and tau."""
    n = len(types)
    t = Trace(given)
    zero: Vector = (0.0, 0.0, 0.0)
    omega, domega = zero, zero
    g = n * JOINT
    acc: Vector = tuple(t.neg(t.number(g + k)) for k in range(3))  # type: ignore[assignment]
    joints = []
    forces = []
    for i in range(n):
        ca, sa, ct, st, d, a = (t.number(i * JOINT + k) for k in range(JOINT))
        axis: Vector = (0.0, sa, ca)  # z_{i-1} in frame i
        if types[i] == "R":
            c: Value = f"c{i}"
            s: Value = f"s{i}"
            rate, accel = f"dq{i}", f"ddq{i}"
            spun = (omega[0], omega[1], t.add(omega[2], rate))
            dspun = (t.add(domega[0], t.mul(omega[1], rate)), t.sub(domega[1], t.mul(omega[0], rate)))
            omega = _rotated_back(t, ca, sa, c, s, spun)
            domega = _rotated_back(t, ca, sa, c, s, (*dspun, t.add(domega[2], accel)))
            r: Vector = (a, t.mul(d, sa), t.mul(d, ca))
            acc = _rotated_back(t, ca, sa, c, s, acc)
        else:
            c, s = ct, st
            offset = t.add(d, f"q{i}")
            omega = _rotated_back(t, ca, sa, c, s, omega)
            domega = _rotated_back(t, ca, sa, c, s, domega)
            r = (a, t.mul(offset, sa), t.mul(offset, ca))
            slide = t.scale(t.mul(2.0, f"dq{i}"), axis)
            acc = _rotated_back(t, ca, sa, c, s, (acc[0], acc[1], t.add(acc[2], f"ddq{i}")))
            acc = t.plus(acc, t.cross(omega, slide))
        acc = t.plus(acc, t.plus(t.cross(domega, r), t.cross(omega, t.cross(omega, r))))
        at = g + GRAVITY + i * LINK
        m = t.number(at)
        h: Vector = (t.number(at + 1), t.number(at + 2), t.number(at + 3))
        I = [t.number(at + 4 + k) for k in range(6)]
        F = t.plus(t.scale(m, acc), t.plus(t.cross(domega, h), t.cross(omega, t.cross(omega, h))))
        N = t.plus(
            _inertia_times(t, I, domega),
            t.plus(t.cross(omega, _inertia_times(t, I, omega)), t.cross(h, acc)),
        )
        joints.append((ca, sa, c, s, r, axis))
        forces.append((F, N))
    taus: list[Value] = [0.0] * n
    f, about = zero, zero  # the force on link i+1 and its moment about o_i, in frame i+1
    for i in range(n - 1, -1, -1):
        F, N = forces[i]
        if i < n - 1:
            ca, sa, c, s, _, _ = joints[i + 1]
            f, moment = t.plus(F, _rotated(t, ca, sa, c, s, f)), t.plus(N, _rotated(t, ca, sa, c, s, about))
        else:
            f, moment = F, N
        r, axis = joints[i][4], joints[i][5]
        about = t.plus(moment, t.cross(r, f))  # about o_{i-1}, the joint's axis, from about o_i
        taus[i] = t.dot(axis, about if types[i] == "R" else f)
    return t, [t.value(x) for x in taus]


def source(types: str, given: Sequence[float]) -> str:
    """The module of the numbers' function and the compiled loop, for joints of these types whose
    numbers have the 0s and ±1s of `given`."""
    t, taus = trace(types, given)
    n = len(types)
    names = [f"k{k}" for k in range(len(t.known))]
    state = []
    for i in range(n):
        if types[i] == "R":
            state += [
                f"        c{i} = math.cos(q[s, {i}] + theta[{i}])",
                f"        s{i} = math.sin(q[s, {i}] + theta[{i}])",
            ]
        state += [f"        q{i}, dq{i}, ddq{i} = q[s, {i}], dq[s, {i}], ddq[s, {i}]"]
    lines = [
        f'"""tau of joints {types} by Newton-Euler, printed by app.robots.compiled_rnea: {len(t.ops)} operations."""',
        "import math",
        "",
        "import numba",
        "import numpy as np",
        "",
        "",
        "def known(n):",
        *t.known,
        f"    return np.array([{', '.join(names)}], dtype=np.float64)",
        "",
        "",
        "@numba.njit(parallel=True, cache=True, nogil=True, error_model='numpy')",
        "def tau(q, dq, ddq, theta, n, known, out):",
        "    for s in numba.prange(q.shape[0]):",
        *[f"        {name} = known[{k}]" for k, name in enumerate(names)],
        *state,
        *["    " + line for line in t.printed(taus)],
        *[f"        out[s, {i}] = r_{i}" for i in range(n)],
        "",
        "",
        f"OPERATIONS = {len(t.ops)}",
        "",
        "",
        "def warm():",
        '    """The loop compiled (or loaded from the cache numba keeps) by a call on two states of zeros."""',
        f"    x, numbers = np.zeros((2, {n})), np.zeros({len(given)})",
        f"    tau(x, x, x, np.zeros({n}), numbers, known(numbers), np.empty((2, {n})))",
        "",
    ]
    return "\n".join(lines)


# the printer's own source and the tracer's: a change to either prints the modules anew
_PRINTER = hashlib.sha256(
    Path(__file__).read_bytes() + Path(str(sys.modules[Trace.__module__].__file__)).read_bytes()
).hexdigest()[:12]


def module_path(types: str, given: Sequence[float]) -> Path:
    """Where the printed module of this pattern lives: the model cache's folder (a temporary one with
    the cache off), named by the printer's source and the pattern."""
    key = hashlib.sha256(repr((types, Trace(given).pattern)).encode()).hexdigest()[:16]
    return _folder() / f"rnea_{_PRINTER}_{types}_{key}.py"


_FOLDER: list[Path] = []


def _folder() -> Path:
    """The printed modules' folder, cleared of those an older printer wrote (and numba's caches of them)."""
    if not _FOLDER:
        if cache.enabled():
            folder = cache.cache_dir() / "rnea"
            folder.mkdir(parents=True, exist_ok=True)
            for old in [*folder.glob("rnea_*"), *folder.glob("__pycache__/rnea_*")]:
                if not old.name.startswith(f"rnea_{_PRINTER}_"):
                    old.unlink(missing_ok=True)
        else:
            folder = Path(tempfile.mkdtemp(prefix="rplab-rnea-"))
        _FOLDER.append(folder)
    return _FOLDER[0]


# A module compiled in a subprocess: importing it and calling its loop once leaves numba's cache
# beside it, which the server's process then loads instead of compiling.
WARM = """
import importlib.util, sys
spec = importlib.util.spec_from_file_location(sys.argv[2], sys.argv[1])
module = sys.modules[sys.argv[2]] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
module.warm()
"""


# numba's threading layer runs one parallel loop at a time (its workqueue layer aborts the process
# on two from two threads), so every kernel's call takes this lock
_RUNNING = threading.Lock()
# one build at a time: each compiles for seconds on a core of its own
_BUILDING = threading.Lock()


class Kernel:
    """One pattern's compiled loop and numbers' function."""

    def __init__(self, module) -> None:
        import numba  # noqa: PLC0415 - imported by the builder's thread only, never at start-up

        self.module, self.numba = module, numba
        self.operations = int(module.OPERATIONS)

    def constants(self, given: Sequence[float]) -> np.ndarray:
        return self.module.known(list(given))

    def __call__(self, q, dq, ddq, theta, given, constants, threads: int = 1) -> np.ndarray:
        out = np.empty_like(q)
        with _RUNNING:
            self.numba.set_num_threads(threads)
            self.module.tau(q, dq, ddq, theta, given, constants, out)
        return out


_KERNELS: dict[Path, Kernel | None] = {}  # a pattern's kernel; None while it is built, or if it failed
_BUILT: dict[Path, threading.Event] = {}
_ASKED: dict[Path, int] = {}  # large batches asked per pattern (BUILD_AFTER)
_LOCK = threading.Lock()


def _name(path: Path) -> str:
    """The printed module's name: numba's cache finds a function's module by it."""
    return f"rplab_printed_{path.stem}"


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(_name(path), path)
    assert spec is not None and spec.loader is not None
    module = sys.modules[_name(path)] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _build(types: str, given: Sequence[float], path: Path) -> None:
    """Print, compile in a subprocess, load: the kernel of this pattern, or None if any step failed."""
    kernel = None
    try:
        with _BUILDING:
            if not path.exists():
                text = source(types, given)
                with tempfile.NamedTemporaryFile("w", dir=path.parent, suffix=".tmp", delete=False) as f:
                    f.write(text)
                os.replace(f.name, path)  # whole or not at all, for a process compiling it at the same time
            subprocess.run(
                [sys.executable, "-c", WARM, str(path), _name(path)],
                check=True,
                capture_output=True,
                timeout=600,
            )
            module = _load(path)
            with _RUNNING:
                module.warm()  # numba loads its cache here
            kernel = Kernel(module)
    except Exception as error:  # numba missing, a failed compile: the batch stays Pinocchio's
        log.warning("compiled Newton-Euler for %s not built: %s", types, error)
        kernel = None
    with _LOCK:
        _KERNELS[path] = kernel
    _BUILT[path].set()


def kernel(types: str, given: Sequence[float], wait: float = 0.0) -> Kernel | None:
    """The compiled kernel of this pattern if it is ready (waiting up to `wait` seconds for it), else
    None, its build started in a thread if none is."""
    path = module_path(types, given)
    with _LOCK:
        if path in _KERNELS:
            found = _KERNELS[path]
            if found is not None or path not in _BUILT or _BUILT[path].is_set():
                return found
            start = False
        elif len(_KERNELS) >= KERNELS:
            return None
        else:
            _KERNELS[path] = None
            _BUILT[path] = threading.Event()
            start = True
    if start:
        threading.Thread(
            target=_build, args=(types, list(given), path), daemon=True, name="rnea-build"
        ).start()
    if wait and _BUILT[path].wait(wait):
        return _KERNELS[path]
    return None


class BatchTau:
    """tau of a batch of states of one description at its values by its compiled kernel, once built."""

    def __init__(self, description: Description, values: dict[str, float] | None = None) -> None:
        self.types = description.joint_types
        self.n = description.n
        self.given, theta = numbers(description, values)
        self.theta = np.array(theta)
        self.numbers = np.array(self.given)
        self._kernel: Kernel | None = None
        self._constants: np.ndarray | None = None
        self.usable = not description.absolute
        self._path: Path | None = None

    def _asked(self) -> int:
        """How many large batches of this pattern this process was asked for, this one included."""
        if self._path is None:
            self._path = module_path(self.types, self.given)
        with _LOCK:
            if len(_ASKED) >= ASKED_KEPT:  # a stream of new robots keeps no memory without end
                _ASKED.clear()
            _ASKED[self._path] = _ASKED.get(self._path, 0) + 1
            return _ASKED[self._path]

    @property
    def built(self) -> bool:
        """Whether the batches are the compiled kernel's by now."""
        return self._kernel is not None

    def ready(self, wait: float = 0.0) -> Kernel | None:
        """The kernel if it is built (its build started otherwise; `wait`: seconds to wait for it)."""
        if self._kernel is None and self.usable:
            found = kernel(self.types, self.given, wait)
            if found is not None:
                self._constants = found.constants(self.given)
                self._kernel = found
        return self._kernel

    def __call__(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, threads: int) -> np.ndarray | None:
        """tau (N, n) of C-contiguous states (N, n) on `threads` threads, or None until the kernel is
        built (the BUILD_AFTER-th batch of BUILD_FROM states or more of its pattern starts its build)."""
        found = self._kernel or (
            self.ready() if len(q) >= BUILD_FROM and self._asked() >= BUILD_AFTER else None
        )
        if found is None:
            return None
        return found(q, dq, ddq, self.theta, self.numbers, self._constants, threads)
