"""Every named scalar the exam asks for, by the name students and the checker use."""

from dataclasses import dataclass
from functools import cache

import sympy as sp

from app import robots
from app.exercises import ex2, ex3, ex4, ex5, rp
from app.model import RP


@dataclass(frozen=True)
class Quantity:
    """One asked-for scalar: its exercise, name, meaning and derived expression."""

    exercise: int
    name: str
    symbol: str  # LaTeX
    meaning: str
    expr: sp.Basic

    @property
    def symbols(self) -> list[str]:
        """The names it depends on, sorted (what an answer may use)."""
        return sorted(sym.name for sym in self.expr.free_symbols)


@cache
def quantities() -> dict[str, Quantity]:
    """All checkable quantities, derived by the solvers, keyed by name."""
    d = robots.model(rp.description())  # the engine's derivation of the exam's robot
    M, c, g, a, Y, J = d["M"], d["c"], d["g"], d["a"], d["Y"], d["J"]
    e2, e3, e4, e5 = ex2.derivation(), ex3.derivation(), ex4.derivation(), ex5.derivation()
    items = [
        Quantity(1, "M11", "M_{11}", "inertia matrix, entry (1,1)", M[0, 0]),
        Quantity(1, "M12", "M_{12}", "inertia matrix, entry (1,2)", M[0, 1]),
        Quantity(1, "M22", "M_{22}", "inertia matrix, entry (2,2)", M[1, 1]),
        Quantity(1, "c1", "c_{1}", "Coriolis/centrifugal term of joint 1", c[0]),
        Quantity(1, "c2", "c_{2}", "Coriolis/centrifugal term of joint 2", c[1]),
        Quantity(1, "g1", "g_{1}", "gravity term of joint 1", g[0]),
        Quantity(1, "g2", "g_{2}", "gravity term of joint 2", g[1]),
        Quantity(1, "a1", "a_{1}", "first dynamic coefficient", a[0]),
        Quantity(1, "a2", "a_{2}", "second dynamic coefficient", a[1]),
        Quantity(1, "a3", "a_{3}", "third dynamic coefficient", a[2]),
        *(
            Quantity(
                1, f"Y{i + 1}{j + 1}", f"Y_{{{i + 1}{j + 1}}}", f"regressor entry ({i + 1},{j + 1})", Y[i, j]
            )
            for i in range(2)
            for j in range(3)
        ),
        Quantity(2, "h1", "h_{1}", "first component of the momentum integral h", e2["h"].expr[0]),
        Quantity(2, "h2", "h_{2}", "second component of the momentum integral h", e2["h"].expr[1]),
        Quantity(
            3, "dq1_star", r"\dot{q}^{*}_{1}", "optimal velocity of joint 1 (RP robot)", e3["dq_star"].expr[0]
        ),
        Quantity(
            3, "dq2_star", r"\dot{q}^{*}_{2}", "optimal velocity of joint 2 (RP robot)", e3["dq_star"].expr[1]
        ),
        Quantity(4, "x_eq", r"\bar{x}", "equilibrium abscissa of the end-effector", e4["x_eq"].expr),
        Quantity(4, "y_eq", r"\bar{y}", "equilibrium ordinate of the end-effector", e4["y_eq"].expr),
        *(
            Quantity(
                4, f"J{i + 1}{j + 1}", f"J_{{{i + 1}{j + 1}}}", f"Jacobian entry ({i + 1},{j + 1})", J[i, j]
            )
            for i in range(2)
            for j in range(2)
        ),
        Quantity(4, "detJ", r"\det J", "determinant of the Jacobian", e4["detJ"].expr),
        Quantity(
            5, "tau1", r"\tau_{1}(t)", "torque at joint 1 along (1), horizontal plane", e5["tau_t"].expr[0]
        ),
        Quantity(
            5, "tau2", r"\tau_{2}(t)", "force at joint 2 along (1), horizontal plane", e5["tau_t"].expr[1]
        ),
        Quantity(5, "T_star", r"T^{*}", "minimum motion time with |tau1| <= tau_max1", e5["T_star"].expr),
    ]
    return {q.name: q for q in items}


# The symbols each exercise's answers may use, beyond those of the quantity itself.
SHORTHAND = {"s1": sp.sin(RP.q1), "c1": sp.cos(RP.q1)}
