"""The exam's vocabulary as the answer checker reads it: its names, the shorthand s1 and c1, and the
dimensions of its symbols; the grammar's parse, allowed names and description with it as the default.

The grammar (app.grammar) is a leaf that knows no exam: every vocabulary is handed to it.
"""

from collections.abc import Mapping

import sympy as sp

from app.exercises import ex3, ex4, ex5, rp, trajectory
from app.grammar import parser
from app.grammar.dimensions import NONE, Table, dim
from app.model import RP
from app.quantities import SHORTHAND
from app.robots.units import dimensions_of

# Every symbol a student may use, by its ASCII name: the engine's joints and the preset's parameters,
# then the symbols each exercise names (trajectory (1), Ex. 3's c, Ex. 4's task and gains, Ex. 5's bound).
SYMBOLS: dict[str, sp.Basic] = {
    symbol.name: symbol
    for symbol in (
        *RP.q,
        *RP.dq,
        *RP.ddq,
        *RP.parameters,
        *trajectory.ARGS,
        trajectory.t,
        ex3.constraint,
        *(getattr(ex4.notation, name) for name in ("Md", "Dd", "Kd", "KD", "KP", "Fd", "xE", "yE")),
        ex5.torque_bound,
    )
}
VOCABULARY: dict[str, sp.Basic] = {**SYMBOLS, **SHORTHAND}  # pi and e come with every vocabulary

# The robot's symbols have the engine's units (its joints' kinds, the preset's parameters); angles (q1, a,
# b) are dimensionless, q2 and k lengths because the exam's joint 2 is prismatic.
DIMENSIONS: Table = {
    **dimensions_of(rp.description()),
    trajectory.a: NONE,
    trajectory.b: NONE,
    trajectory.k: dim(m=1),
    trajectory.T: dim(sec=1),
    trajectory.t: dim(sec=1),
    ex3.constraint: dim(kg=1, m=2, sec=-1),  # the constrained momentum of the revolute joint 1
    ex4.notation.Md: dim(kg=1),
    ex4.notation.Dd: dim(kg=1, sec=-1),
    ex4.notation.Kd: dim(kg=1, sec=-2),
    ex4.notation.KD: dim(sec=-1),
    ex4.notation.KP: dim(sec=-2),
    ex4.notation.Fd: dim(kg=1, m=1, sec=-2),
    ex4.notation.xE: dim(m=1),
    ex4.notation.yE: dim(m=1),
    ex5.torque_bound: dim(kg=1, m=2, sec=-2),
}


def parse(text: str, names: Mapping[str, sp.Basic] | None = None) -> sp.Basic:
    """The grammar's parse, in `names` (default: the exam's vocabulary)."""
    return parser.parse(text, VOCABULARY if names is None else names)


def allowed_names(names: Mapping[str, sp.Basic] | None = None) -> list[str]:
    """Every name an answer may use in `names` (default: the exam's vocabulary)."""
    return parser.allowed_names(VOCABULARY if names is None else names)


def grammar() -> dict:
    """The grammar's description in the exam's vocabulary (GET /api/check/grammar)."""
    return parser.grammar(SYMBOLS, SHORTHAND)
