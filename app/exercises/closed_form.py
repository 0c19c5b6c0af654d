"""The exam's own closed forms (h along (1), T*, dq*, the contact task's law) compiled once to numpy.

The terms of the dynamic model itself are the engine's (app.exercises.rp); these are the steps the
exam derives from them, functions of the state and the robot's parameters in the preset's order.
"""

from collections.abc import Callable

import numpy as np
import sympy as sp

from app.model import RP
from app.robots.numeric import broadcast_shape

STATE = (RP.q1, RP.q2, RP.dq1, RP.dq2, RP.ddq1, RP.ddq2)
ARGS = (*STATE, *RP.parameters)


def compile_expr(args: tuple[sp.Symbol, ...], expr: sp.Basic, module: str = "numpy") -> Callable:
    """lambdify with common subexpressions shared; called only at start-up."""
    return sp.lambdify(args, expr, modules=module, cse=True)


def compile_vector(args: tuple[sp.Symbol, ...], expr: sp.Matrix) -> Callable:
    """A vectorized function: array inputs of shape (N,) give an (N, len(expr)) array.

    Entries are compiled as a list so that constant entries broadcast too.
    """
    fn = sp.lambdify(args, list(expr), modules="numpy", cse=True)

    def evaluate(*values):
        # Each entry is written into one preallocated array (a constant one broadcast there): per
        # call a few microseconds, where stacking broadcast views cost tens for a short vector.
        entries = fn(*values)
        shape = broadcast_shape(entries)
        out = np.empty((*shape, len(entries)))
        for i, entry in enumerate(entries):
            out[..., i] = entry
        return out

    return evaluate


def compile_columns(args: tuple[sp.Symbol, ...], expr: sp.Matrix) -> Callable:
    """compile_vector's function giving each entry as its own contiguous array: a tuple of len(expr).

    The very code compile_vector runs, so the same numbers bit for bit; where the entries are wanted
    one by one (a JSON answer's columns), writing them into an (N, k) array and copying each column out
    again cost as much as two of the entries' own operations.
    """
    fn = sp.lambdify(args, list(expr), modules="numpy", cse=True)

    def evaluate(*values):
        entries = fn(*values)
        shape = broadcast_shape(entries)
        return tuple(_column(entry, shape) for entry in entries)

    return evaluate


def _column(entry, shape: tuple[int, ...]) -> np.ndarray:
    """An entry as a float array of the batch's shape: the entry itself when it is one already."""
    if type(entry) is np.ndarray and entry.shape == shape and entry.dtype == np.float64:
        return entry
    # a constant (or narrower) entry, broadcast as compile_vector's assignment broadcasts it
    return np.full(shape, entry, dtype=float)
