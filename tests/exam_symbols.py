"""The exam's symbols by attribute (exam.q1, exam.Kd), for tests: those the answer checker's vocabulary
collects from the engine and the exercises, with the robot's joint vectors and parameters."""

import sympy as sp

from app.check.vocabulary import SYMBOLS
from app.model import RP

BY_NAME = SYMBOLS
ROBOT_SYMBOLS = RP.parameters
q, dq, ddq = RP.q, RP.dq, RP.ddq


def __getattr__(name: str) -> sp.Basic:
    if name in SYMBOLS:
        return SYMBOLS[name]
    raise AttributeError(name)
