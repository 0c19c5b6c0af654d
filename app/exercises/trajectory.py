"""Trajectory (1) of the exam: q1 = a + b (1 - cos(pi t / T)), q2 = k, t in [0, T]."""

from dataclasses import asdict, dataclass

import sympy as sp

from app.robots.parameters import check_number

# Its symbols, named as the answer checker reads them (positive: sympy keeps the exam's forms).
a, b, k, T = sp.symbols("a b k T", positive=True)
t = sp.Symbol("t", nonnegative=True)
ARGS = (a, b, k, T)  # Trajectory.values()'s order
UNITS = {"a": "rad", "b": "rad", "k": "m", "T": "s"}


@dataclass(frozen=True)
class Trajectory:
    """Parameters of eq. (1); b, k and T are positive, a is any finite angle."""

    a: float = 0.3
    b: float = 0.6
    k: float = 0.4
    T: float = 2.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", check_number("a", self.a, float("-inf"), True))
        for name in ("b", "k", "T"):
            object.__setattr__(self, name, check_number(name, getattr(self, name)))

    def values(self) -> tuple[float, float, float, float]:
        return (self.a, self.b, self.k, self.T)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


DEFAULT_TRAJECTORY = Trajectory()
