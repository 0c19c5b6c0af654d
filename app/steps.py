"""A derivation step: one named sympy result with its LaTeX, MathML and plain-text forms."""

from dataclasses import dataclass
from functools import cached_property

import sympy as sp
from latex2mathml.converter import convert as latex_to_mathml

from app import symbols as s

# Display names in the exam's notation: dotted velocities, c1/s1 shorthand.
_S1, _C1 = sp.symbols("s1 c1", real=True)
LATEX_NAMES = {
    s.dq1: r"\dot{q}_{1}",
    s.dq2: r"\dot{q}_{2}",
    s.ddq1: r"\ddot{q}_{1}",
    s.ddq2: r"\ddot{q}_{2}",
    s.dc1: r"d_{c1}",
    s.g0: r"g_{0}",
    s.xE: r"x_{E}",
    s.yE: r"y_{E}",
    s.Md: r"M_{d}",
    s.Dd: r"D_{d}",
    s.Kd: r"K_{d}",
    s.KD: r"K_{D}",
    s.KP: r"K_{P}",
    s.Fd: r"F_{d}",
    s.Ke: r"K_{e}",
    s.De: r"D_{e}",
    s.tau_max1: r"\tau_{\max,1}",
    s.dx: r"\dot{x}",
    s.dy: r"\dot{y}",
    s.Fx: r"F_{x}",
    s.Fy: r"F_{y}",
    s.ax: r"a_{x}",
    s.ay: r"a_{y}",
    _S1: r"s_{1}",
    _C1: r"c_{1}",
}


def latex(expr: sp.Basic) -> str:
    """LaTeX in the exam's notation (sin q1, cos q1 shown as s1, c1)."""
    shown = expr.subs({sp.sin(s.q1): _S1, sp.cos(s.q1): _C1}) if hasattr(expr, "subs") else expr
    return sp.latex(shown, symbol_names=LATEX_NAMES, mat_delim="(")


def text(expr: sp.Basic) -> str:
    """Plain text in the syntax that /api/check accepts (vectors as lists, matrices as rows)."""
    if isinstance(expr, sp.MatrixBase) and expr.cols == 1:
        return "[" + ", ".join(text(e) for e in expr) + "]"
    if isinstance(expr, sp.MatrixBase):
        rows = [", ".join(text(e) for e in expr.row(i)) for i in range(expr.rows)]
        return "[" + ", ".join(f"[{r}]" for r in rows) + "]"
    return sp.sstr(expr)


def mathml(latex_source: str, display: str = "block") -> str:
    """MathML Core markup that browsers render natively (no JavaScript)."""
    return latex_to_mathml(latex_source, display=display)


@dataclass(frozen=True)
class Step:
    """One named step of a derivation, e.g. ``M(q)`` or ``C_1(q)``."""

    key: str
    title: str
    symbol: str  # LaTeX of the left-hand side, e.g. "M(q)"
    expr: sp.Basic

    @cached_property
    def latex(self) -> str:
        return f"{self.symbol} = {latex(self.expr)}"

    @cached_property
    def mathml(self) -> str:
        return mathml(self.latex)

    @cached_property
    def text(self) -> str:
        return text(self.expr)

    def as_dict(self) -> dict[str, str]:
        return {
            "key": self.key,
            "title": self.title,
            "latex": self.latex,
            "mathml": self.mathml,
            "text": self.text,
        }
