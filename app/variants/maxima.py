"""A small printer from sympy to Maxima (sympy has none), for STACK's question variables.

Maxima differs from sympy's string form in: powers (^, not **), constants (%pi, %e), and exact
rationals inside powers. Only the nodes rplab's answers contain are supported; any other node
is an error rather than a silently wrong formula.
"""

import sympy as sp
from sympy.printing.precedence import PRECEDENCE, precedence
from sympy.printing.str import StrPrinter

FUNCTIONS = {"sin": "sin", "cos": "cos", "tan": "tan", "exp": "exp", "Abs": "abs", "sqrt": "sqrt"}


class MaximaPrinter(StrPrinter):
    """sympy -> Maxima text: the same tree, Maxima's spelling."""

    # sympy's StrPrinter._print_Pow signature.
    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:  # noqa: ARG002
        base, exp = expr.as_base_exp()
        if exp == sp.S.Half:
            return f"sqrt({self._print(base)})"
        if exp == -sp.S.Half:
            return f"1/sqrt({self._print(base)})"
        if exp == -1:
            return f"1/{self.parenthesize(base, PRECEDENCE['Mul'], strict=False)}"
        b = self.parenthesize(base, PRECEDENCE["Pow"], strict=True)
        e = self._print(exp)
        if not (exp.is_Integer and exp >= 0):
            e = f"({e})"
        return f"{b}^{e}"

    def _print_Pi(self, expr) -> str:  # noqa: ARG002 - sympy's printer method signature
        return "%pi"

    def _print_Exp1(self, expr) -> str:  # noqa: ARG002 - sympy's printer method signature
        return "%e"

    def _print_ImaginaryUnit(self, expr) -> str:  # noqa: ARG002 - sympy's printer method signature
        return "%i"

    def _print_Float(self, expr: sp.Float) -> str:
        return repr(float(expr))

    def _print_Function(self, expr) -> str:
        name = type(expr).__name__
        if name not in FUNCTIONS:
            raise ValueError(f"no Maxima spelling for the function {name}")
        return f"{FUNCTIONS[name]}({', '.join(self._print(a) for a in expr.args)})"

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return expr.name

    def emptyPrinter(self, expr):
        raise ValueError(f"no Maxima spelling for {type(expr).__name__}")


def maxima(expr: sp.Basic) -> str:
    """The Maxima text of a sympy expression (rationals exact, pi as %pi)."""
    return MaximaPrinter({"order": "none"}).doprint(sp.sympify(expr))


def precedence_of(expr: sp.Basic) -> int:
    return precedence(expr)
