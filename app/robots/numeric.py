"""A robot's model compiled once to vectorized numpy functions of (q, dq, ddq, parameters).

Every function takes arrays of states of shape (N, n) (or one state of shape (n,))
and parameter values in the description's order, and returns arrays with the
state axis first: M (N, n, n), c g tau (N, n), Y (N, n, r), tool (N, 3), and
the kinematics the 3D lab draws: frames (N, n+1, 4, 4), origins (N, n+1, 3),
rotations (N, n+1, 3, 3), centres of mass (N, n, 3).
"""

import builtins
import importlib
import marshal
import types
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from app.robots import straight_line
from app.robots.derivation import RobotModel
from app.robots.description import STOPPING_RATE

_ndarray = np.ndarray  # one name to look up in the one-state calls' checks, not np and its attribute


def _lambdified(args: tuple, entries: list[sp.Expr]) -> tuple[bytes, dict]:
    """lambdify with shared subexpressions, as its marshalled code and the globals it names: what a
    process that did not print nor compile it needs to make the function (`_compile`)."""
    fn = sp.lambdify(args, entries, modules="numpy", cse=True)
    names: dict = {}
    for name in _global_names(fn.__code__) & set(fn.__globals__):
        value = fn.__globals__[name]
        names[name] = ("module", value.__name__) if isinstance(value, types.ModuleType) else ("value", value)
    return marshal.dumps(fn.__code__), names


def _global_names(code: types.CodeType) -> set[str]:
    out = set(code.co_names)
    for constant in code.co_consts:
        if isinstance(constant, types.CodeType):
            out |= _global_names(constant)
    return out


def broadcast_shape(*groups) -> tuple[int, ...]:
    """The shape the arrays among the groups' items broadcast to (floats count as ()): one compare per
    item when they share a shape, as a batch's do, where np.broadcast_shapes cost tens of microseconds."""
    shape: tuple[int, ...] = ()
    for group in groups:
        for x in group:
            if type(x) is _ndarray:
                if x.shape != shape:
                    shape = np.broadcast_shapes(shape, x.shape)
            elif not isinstance(x, int | float):  # a numpy scalar or a sequence
                shape = np.broadcast_shapes(shape, np.shape(x))
    return shape


def _compile(lambdified: tuple[bytes, dict]) -> Callable:
    """The function of `_lambdified`; constant entries broadcast to the states' shape."""
    code, names = lambdified
    namespace: dict = {"__builtins__": builtins}
    for name, (kind, value) in names.items():
        namespace[name] = importlib.import_module(value) if kind == "module" else value
    fn = types.FunctionType(marshal.loads(code), namespace)

    def evaluate(*values):
        entries = fn(*values)
        # the arguments' shape too: entries constant in the state (a gantry's M) keep the state axis
        shape = broadcast_shape(values, entries)
        # each entry written into one new array (a constant one broadcast there): a few microseconds
        # per call, where converting, broadcasting and stacking each entry cost tens on a short batch
        out = np.empty((*shape, len(entries)))
        for k, entry in enumerate(entries):
            out[..., k] = entry
        return out

    return evaluate


@dataclass(frozen=True)
class CompiledRobot:
    """Numeric M, c, g, tau, Y, a and the tool position of one robot."""

    n: int
    r: int
    parameter_names: tuple[str, ...]
    _M: Callable
    _c: Callable
    _g: Callable
    _tau: Callable
    _Y: Callable
    _a: Callable
    _tool: Callable
    _frames: Callable  # the top three rows of every T_0^i, flattened
    _coms: Callable
    # one state's M, c, g, tau and the PD + gravity loop on floats (app.robots.straight_line)
    _M1: Callable
    _c1: Callable
    _g1: Callable
    _tau1: Callable
    closed_loop: Callable

    def parameter_values(self, values: dict[str, float]) -> dict[str, float]:
        """The parameters as closed_loop takes them: the values by name (it keeps their constants)."""
        return values

    def _one(self, *states) -> list | None:
        """q (and dq, ddq) of one state as lists of floats; None when any is a batch of states."""
        out, shape = [], (self.n,)
        for x in states:
            if type(x) is not np.ndarray:
                x = np.asarray(x, dtype=float)
            if x.shape != shape:
                return None
            out.append(x.tolist())
        return out

    def _args(self, q, dq=None, ddq=None) -> list:
        q = np.asarray(q, dtype=float)
        zeros = np.zeros_like(q) if dq is None or ddq is None else None
        dq = zeros if dq is None else np.asarray(dq, dtype=float)
        ddq = zeros if ddq is None else np.asarray(ddq, dtype=float)
        return [*_joints(q), *_joints(dq), *_joints(ddq)]

    def _values(self, values: dict[str, float]) -> list[float]:
        return [float(values[name]) for name in self.parameter_names]

    # One state given as 1-D arrays, the simulations', solvers' and readouts' call, goes straight to the
    # printed code on floats: a 1-D array's length is checked by the code's unpacking (a batch is 2-D).

    def M(self, q, values: dict[str, float]) -> np.ndarray:
        if type(q) is _ndarray and q.ndim == 1:
            return self._M1(q.tolist(), values)
        one = self._one(q)
        if one is not None:
            return self._M1(*one, values)
        out = self._M(*self._args(q), *self._values(values))
        return out.reshape(*out.shape[:-1], self.n, self.n)

    def c(self, q, dq, values: dict[str, float]) -> np.ndarray:
        if type(q) is type(dq) is _ndarray and q.ndim == dq.ndim == 1:
            return self._c1(q.tolist(), dq.tolist(), values)
        one = self._one(q, dq)
        if one is not None:
            return self._c1(*one, values)
        return self._c(*self._args(q, dq), *self._values(values))

    def g(self, q, values: dict[str, float]) -> np.ndarray:
        if type(q) is _ndarray and q.ndim == 1:
            return self._g1(q.tolist(), values)
        one = self._one(q)
        if one is not None:
            return self._g1(*one, values)
        return self._g(*self._args(q), *self._values(values))

    def tau(self, q, dq, ddq, values: dict[str, float]) -> np.ndarray:
        if type(q) is type(dq) is type(ddq) is _ndarray and q.ndim == dq.ndim == ddq.ndim == 1:
            return self._tau1(q.tolist(), dq.tolist(), ddq.tolist(), values)
        one = self._one(q, dq, ddq)
        if one is not None:
            return self._tau1(*one, values)
        return self._tau(*self._args(q, dq, ddq), *self._values(values))

    def Y(self, q, dq, ddq, values: dict[str, float]) -> np.ndarray:
        out = self._Y(*self._args(q, dq, ddq), *self._values(values))
        return out.reshape(*out.shape[:-1], self.n, self.r)

    def coefficients(self, values: dict[str, float]) -> np.ndarray:
        return self._a(*self._values(values))

    def regressor_torque(self, q, dq, ddq, values: dict[str, float]) -> np.ndarray:
        """Y(q, dq, ddq) a: the linear parametrization's torque, equal to tau (Exercise 1b)."""
        return np.einsum("...ij,j->...i", self.Y(q, dq, ddq, values), self.coefficients(values))

    def tool(self, q, values: dict[str, float]) -> np.ndarray:
        """The tool point in frame 0 (x, y, z)."""
        return self._tool(*self._args(q), *self._values(values))

    def frames(self, q, values: dict[str, float]) -> np.ndarray:
        """The homogeneous transforms T_0^i, i = 0..n, from the DH table: shape (..., n+1, 4, 4)."""
        top = self._frames(*self._args(q), *self._values(values))
        top = top.reshape(*top.shape[:-1], self.n + 1, 3, 4)
        bottom = np.broadcast_to(np.array([0.0, 0.0, 0.0, 1.0]), (*top.shape[:-2], 1, 4))
        return np.concatenate([top, bottom], axis=-2)

    def origins(self, q, values: dict[str, float]) -> np.ndarray:
        """The origins of frames 0..n in frame 0: shape (..., n+1, 3)."""
        return self.frames(q, values)[..., :3, 3]

    def rotations(self, q, values: dict[str, float]) -> np.ndarray:
        """The orientations R_0^i of frames 0..n: shape (..., n+1, 3, 3)."""
        return self.frames(q, values)[..., :3, :3]

    def coms(self, q, values: dict[str, float]) -> np.ndarray:
        """Every link's centre of mass in frame 0: shape (..., n, 3)."""
        out = self._coms(*self._args(q), *self._values(values))
        return out.reshape(*out.shape[:-1], self.n, 3)


def _joints(x: np.ndarray):
    """The joints' values of states (..., n), joint first: a transpose (a view) up to a batch of states."""
    return x.T if x.ndim <= 2 else np.moveaxis(x, -1, 0)


def _array(entries: list[str], shape: tuple[int, ...]) -> list[str]:
    """Lines returning the entries, row after row, as a new float array of the shape: numpy sets a few
    floats into an empty array faster than it converts a tuple of them (which finds their type first)."""
    lines = [f"out = _empty({len(entries)})", *(f"out[{k}] = {e}" for k, e in enumerate(entries))]
    return [*lines, f"return out.reshape{shape}" if len(shape) > 1 else "return out"]


def _symmetric(n: int) -> list[str]:
    """A symmetric matrix's entries, row after row, named by its lower triangle's entries e_k."""
    index = {pair: k for k, pair in enumerate(straight_line.lower(n))}
    return [f"e_{index[max(i, j), min(i, j)]}" for i in range(n) for j in range(n)]


def smoothed(friction: sp.Matrix) -> sp.Matrix:
    """Friction with sign(dq) as tanh(dq / STOPPING_RATE): a simulation's integrator steps through a joint
    stopping, where sign's jump would make it shrink its steps without end (stiction is beyond the model)."""
    return friction.replace(sp.sign, lambda x: sp.tanh(x / sp.Float(STOPPING_RATE)))


def compile_model(model: RobotModel, tool_3d: sp.Matrix) -> CompiledRobot:
    """Compile every numeric quantity of one model (once per robot and process)."""
    return from_code(compiled_code(model, tool_3d))


def compiled_code(model: RobotModel, tool_3d: sp.Matrix) -> dict:
    """Every numeric quantity of one model printed and compiled, as marshalled code (picklable).

    The printing and compiling is the costly part, and compile() holds the GIL for up to a second
    on a large model: a server runs this in a worker process and only loads the result (`from_code`).
    """
    state = (*model.q, *model.dq, *model.ddq)
    args = (*state, *model.parameters)
    q, dq, ddq, parameters = model.q, model.dq, model.ddq, model.parameters
    lower = [model.M[i, j] for i, j in straight_line.lower(model.n)]
    n = model.n
    vector = _array([f"e_{k}" for k in range(n)], (n,))
    return {
        "n": model.n,
        "r": model.r,
        "parameter_names": tuple(p.name for p in model.parameters),
        "_M": _lambdified(args, list(model.M)),
        "_c": _lambdified(args, list(model.c)),
        "_g": _lambdified(args, list(model.g)),
        "_tau": _lambdified(args, list(model.tau)),
        "_Y": _lambdified(args, list(model.Y)),
        "_a": _lambdified(tuple(model.parameters), list(model.coefficients)),
        "_tool": _lambdified(args, list(tool_3d)),
        "_frames": _lambdified(args, [e for T in model.frames for e in T[:3, :]]),
        "_coms": _lambdified(args, [e for p in model.coms for e in p]),
        "_M1": ("M", straight_line.code("M", [q, parameters], lower, _array(_symmetric(n), (n, n)))),
        "_c1": ("c", straight_line.code("c", [q, dq, parameters], list(model.c), vector)),
        "_g1": ("g", straight_line.code("g", [q, parameters], list(model.g), vector)),
        "_tau1": ("tau", straight_line.code("tau", [q, dq, ddq, parameters], list(model.tau), vector)),
        "closed_loop": (
            "closed_loop",
            straight_line.regulation_code(
                model.q, model.dq, model.parameters, model.M, list(model.c + smoothed(model.friction))
            ),
        ),
    }


def from_code(code: dict) -> CompiledRobot:
    """The CompiledRobot of `compiled_code`'s result: loading code, no printing nor compiling."""
    fields: dict[str, Any] = {}
    for name, value in code.items():
        if name.endswith("1") or name == "closed_loop":
            function, compiled = value
            fields[name] = straight_line.loaded(function, compiled, code["parameter_names"])
        elif name.startswith("_"):
            fields[name] = _compile(value)
        else:
            fields[name] = value
    return CompiledRobot(**fields)
