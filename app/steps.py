"""A derivation step: one named sympy result with its LaTeX, MathML and plain-text forms."""

import re
from dataclasses import dataclass
from functools import cached_property

import sympy as sp
from latex2mathml.converter import convert as latex_to_mathml

# The exam's notation for names the patterns below do not spell: subscripted capitals, the torque bound.
NOTATION = {
    "xE": r"x_{E}",
    "yE": r"y_{E}",
    "Md": r"M_{d}",
    "Dd": r"D_{d}",
    "Kd": r"K_{d}",
    "KD": r"K_{D}",
    "KP": r"K_{P}",
    "Fd": r"F_{d}",
    "Ke": r"K_{e}",
    "De": r"D_{e}",
    "tau_max1": r"\tau_{\max,1}",
    "dx": r"\dot{x}",
    "dy": r"\dot{y}",
    "Fx": r"F_{x}",
    "Fy": r"F_{y}",
    "ax": r"a_{x}",
    "ay": r"a_{y}",
}


_PATTERNS = (
    (re.compile(r"ddq(\d+)\Z"), lambda m: rf"\ddot{{q}}_{{{m[1]}}}"),
    (re.compile(r"dq(\d+)\Z"), lambda m: rf"\dot{{q}}_{{{m[1]}}}"),
    (re.compile(r"dc(\d+)\Z"), lambda m: rf"d_{{c{m[1]}}}"),
    (re.compile(r"([A-Za-z]+)(\d+)([a-z]*)\Z"), lambda m: rf"{m[1]}_{{{m[2]}{m[3]}}}"),
)


def latex_name(name: str) -> str:
    """Any robot's parameter in the exam's notation: dq3 as q3 dotted, dc2 as d_c2, I2x as I_2x."""
    for pattern, replacement in _PATTERNS:
        if pattern.match(name):
            return pattern.sub(replacement, name)
    return name


def _shorthand(expr: sp.Basic) -> dict:
    """sin(q1) -> s1, cos(q2 + q3) -> c23: the exam's shorthand for every trigonometric atom of q."""
    out = {}
    for f in expr.atoms(sp.sin, sp.cos):
        arg = f.args[0]
        terms = sp.Add.make_args(arg)
        if all(t.is_Symbol and re.fullmatch(r"q\d", t.name) for t in terms):
            digits = "".join(sorted(t.name[1:] for t in terms))
            out[f] = sp.Symbol(f"{'s' if f.func is sp.sin else 'c'}_{{{digits}}}", real=True)
    return out


def latex(expr: sp.Basic) -> str:
    """LaTeX in the exam's notation (sin q1, cos(q2 + q3) shown as s1, c23)."""
    shown = expr.xreplace(_shorthand(expr)) if isinstance(expr, sp.Basic) else expr
    names = {
        sym: NOTATION.get(sym.name) or latex_name(sym.name) for sym in getattr(shown, "free_symbols", ())
    }
    return sp.latex(shown, symbol_names=names, mat_delim="(")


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
    return tight_indices(latex_to_mathml(latex_source, display=display))


def tight_indices(markup: str) -> str:
    """Subscripts such as tau_{max,1} set tight: 'max' as a name, no operator space at the comma."""
    markup = markup.replace("<mo>max</mo>", "<mi>max</mi>").replace("<mo>min</mo>", "<mi>min</mi>")
    return markup.replace("<mo>&#x0002C;</mo><mn>", '<mo lspace="0" rspace="0">&#x0002C;</mo><mn>')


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
