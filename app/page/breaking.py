"""Long formulas broken over rows that fit a phone and a page: one sum's terms, a few per row.

MathML Core has no automatic line breaking, so a long vector such as Exercise 4's control law is
laid out here as a table: component = first terms, then '+ more terms' on the rows below.
"""

import re

import sympy as sp

from app.page.spoken import spoken, with_alttext
from app.steps import Step, latex, mathml

ROW_CHARS = 30  # visible characters per row: about a 390 px phone at the page's size
MIN_CHARS = 60  # formulas shorter than this stay on one row


def _inner(tex: str) -> str:
    """The MathML children of a TeX fragment (without its <math> element)."""
    markup = mathml(tex, "inline")
    return re.sub(r"^<math[^>]*>|</math>$", "", markup)


def _component_names(symbol: str, count: int) -> list[str]:
    if count == 1:
        return [symbol]
    if re.fullmatch(r"\\?[A-Za-z]+", symbol):
        return [f"{symbol}_{{{i}}}" for i in range(1, count + 1)]
    return [f"\\left({symbol}\\right)_{{{i}}}" for i in range(1, count + 1)]


def _terms(expr: sp.Basic, depth: int = 3) -> list[sp.Basic]:
    """expr's terms; a term too long for a row is distributed over its longest sum (a few levels)."""
    out = []
    for term in expr.as_ordered_terms() if isinstance(expr, sp.Add) else [expr]:
        factors = sp.Mul.make_args(term)
        sums = [f for f in factors if isinstance(f, sp.Add)]
        if depth and sums and len(spoken(latex(term))) > ROW_CHARS:
            widest = max(sums, key=lambda f: len(spoken(latex(f))))
            rest = [f for f in factors if f is not widest]
            for part in widest.as_ordered_terms():
                out.extend(_terms(sp.Mul(*rest, part, evaluate=False), depth - 1))
        else:
            out.append(term)
    return out


def _rows(expr: sp.Basic) -> list[str]:
    """The TeX of expr's terms packed into rows of about ROW_CHARS visible characters."""
    terms = _terms(expr)
    rows: list[list[str]] = [[]]
    width = 0
    for index, term in enumerate(terms):
        tex = latex(term)
        if index:
            tex = f"- {tex[1:].lstrip()}" if tex.startswith("-") else f"+ {tex}"
        size = len(spoken(tex))
        if rows[-1] and width + size > ROW_CHARS:
            rows.append([])
            width = 0
        rows[-1].append(tex)
        width += size
    return [" ".join(row) for row in rows]


def broken(step: Step) -> str | None:
    """The step as a MathML table of rows, or None when it is short or not a sum or vector."""
    expr = step.expr
    if len(spoken(step.latex)) < MIN_CHARS:
        return None
    if isinstance(expr, sp.MatrixBase) and expr.cols == 1:
        components = list(expr)
    elif isinstance(expr, sp.Add):
        components = [expr]
    else:
        return None
    table = []
    for name, component in zip(_component_names(step.symbol, len(components)), components, strict=True):
        for i, row in enumerate(_rows(component)):
            left = f"{_inner(name)}<mo>=</mo>" if i == 0 else ""
            indent = "" if i == 0 else '<mspace width="1em"></mspace>'
            table.append(
                f'<mtr><mtd style="text-align:right">{left}</mtd>'
                f'<mtd style="text-align:left">{indent}{_inner(row)}</mtd></mtr>'
            )
    markup = (
        '<math xmlns="http://www.w3.org/1998/Math/MathML" display="block">'
        f'<mtable class="broken">{"".join(table)}</mtable></math>'
    )
    return with_alttext(markup, f"{spoken(step.symbol)} = {step.text}")
