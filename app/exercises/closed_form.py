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
