"""What the placeholders of content/ stand for: the solvers' own steps, differences and remarks.

``{{math:SOURCE.KEY}}`` prints a derivation step as MathML (display on a line
of its own, inline inside a sentence). Sources: ``model`` (app.model),
``model.balanced`` (dc1 = 0), ``traj`` (eq. (1) and its derivatives), ``ex2``..``ex5``
(the exercise solvers) and ``quantity`` (app.quantities). ``{{diff:NAME}}``
shows where the printed solution differs (app.printed.differences()),
``{{remark:KEY}}`` an app.printed.REMARKS note, ``{{minimality:ex1}}`` the
rank discussion of Exercise 1b, ``{{independent:ex2}}`` what h does not depend on.
"""

import html
import re
from functools import cache

import sympy as sp

from app import ROOT, model
from app.check.vocabulary import SYMBOLS
from app.exercises import ex1, ex2, ex3, ex4, ex5
from app.exercises.rp import DEFAULT_ROBOT
from app.page.breaking import broken, entrywise
from app.page.mathdown import PlaceholderError, make_renderer
from app.page.spoken import mathml, spoken
from app.printed import REMARKS, differences
from app.quantities import quantities
from app.steps import Step, latex


@cache
def steps() -> dict[str, Step]:
    """Every derivation step the content may cite, keyed 'source.key'."""
    a_bal, Y_bal = model.balanced_parametrization()
    sources: dict[str, dict[str, Step]] = {
        "model": model.derivation().steps,
        "model.balanced": {
            "a": Step("a", "Coefficients with dc1 = 0", r"a_{\mathrm{bal}}", a_bal),
            "Y": Step("Y", "Regressor with dc1 = 0", r"Y_{\mathrm{bal}}", Y_bal),
        },
        "traj": {
            "q": Step("q", "Trajectory (1)", r"q(t)", ex2.trajectory_position()),
            "dq": Step("dq", "Velocity along (1)", r"\dot{q}(t)", ex2.trajectory_velocity()),
            "ddq": Step("ddq", "Acceleration along (1)", r"\ddot{q}(t)", ex2.trajectory_acceleration()),
        },
        "ex2": ex2.derivation(),
        "ex3": {**ex3.derivation(), **ex3.general_derivation()},
        "ex4": {**ex4.derivation(), **ex4.control_law_structure()},
        "ex5": ex5.derivation(),
        "quantity": {name: Step(name, q.meaning, q.symbol, q.expr) for name, q in quantities().items()},
    }
    return {f"{source}.{key}": step for source, table in sources.items() for key, step in table.items()}


def _slug(key: str) -> str:
    return key.replace(".", "-")


def math(key: str, display: bool) -> str:
    """A step as MathML: a scrollable display block, or inline markup."""
    try:
        step = steps()[key]
    except KeyError:
        raise PlaceholderError(f"no derivation step {key!r}; known: {', '.join(steps())}") from None
    text = f"{spoken(step.symbol)} = {step.text}"
    if not display:
        return mathml(step.latex, display="inline", text=text)
    # No tab stop and no label here: page.js makes a formula focusable only if it must scroll.
    markup = broken(step) or mathml(step.latex, text=text)
    by_entry = entrywise(step)
    if by_entry:  # the matrix on a wide screen and on paper, its entries one per row on a phone
        markup = f'<div class="wide">{markup}</div><div class="narrow">{by_entry}</div>'
    return (
        f'<div class="formula" id="step-{_slug(key)}" data-step="{html.escape(key)}" '
        f'data-title="{html.escape(step.title)}">{markup}</div>'
    )


NOTES = ROOT / "content" / "notes"


def note(key: str, plain: str) -> str:
    """The typeset form (content/notes/KEY.md, math as MathML) of a note whose plain text is app.printed's."""
    path = NOTES / f"{key}.md"
    if not path.exists():
        return html.escape(plain)
    rendered = make_renderer(resolve)(path.read_text(encoding="utf-8")).strip()
    return re.sub(r"^<p>(.*)</p>$", r"\1", rendered, flags=re.S)


def diff(name: str) -> str:
    """The printed solution's form, the derived one and why they differ, at the formula."""
    found = [d for d in differences() if d.quantity == name]
    if not found:
        raise PlaceholderError(f"no recorded difference for {name!r}")
    d = found[0]
    symbol = quantities()[name].symbol
    return (
        f'<aside class="printed-diff" id="diff-{name}" role="note" aria-labelledby="diff-{name}-h">'
        f'<p class="note-head" id="diff-{name}-h"><strong>The printed solution differs here</strong> '
        f"(Exercise {d.exercise}, {mathml(symbol, 'inline')})</p>"
        f'<dl><dt>Printed</dt><dd class="printed">{mathml(f"{symbol} = {latex(d.printed)}", "inline")}</dd>'
        f'<dt>Derived</dt><dd class="derived">{mathml(f"{symbol} = {latex(d.derived)}", "inline")}</dd>'
        f"<dt>Why</dt><dd>{note(name, d.explanation)}</dd></dl></aside>"
    )


def remark(key: str) -> str:
    """A remark on the printed text, shown beside the formula it concerns."""
    found = [r for r in REMARKS if r.key == key]
    if not found:
        raise PlaceholderError(f"no remark {key!r}")
    r = found[0]
    return (
        f'<aside class="printed-diff remark" id="remark-{key}" role="note">'
        f'<p class="note-head"><strong>A remark on the printed solution</strong> (Exercise {r.exercise})</p>'
        f"<p>{note(key, r.text)}</p></aside>"
    )


def minimality() -> str:
    """Exercise 1b: the numerical ranks behind the minimality discussion, for the default robot."""
    m = ex1.minimality(DEFAULT_ROBOT)
    rows = [
        ("general case", "3", m["rank_of_stacked_regressor"]),
        ("balanced first link, dc1 = 0 m (two coefficients)", "2", m["balanced_rank"]),
        ("horizontal plane, g0 = 0 m/s²", "3", m["horizontal_rank"]),
    ]
    body = "".join(
        f"<tr><th scope='row'>{html.escape(case)}</th><td>{cols}</td><td>{rank}</td></tr>"
        for case, cols, rank in rows
    )
    return (
        '<div class="minimality"><table><caption>Rank of Y stacked at 40 random states '
        f"(default robot, l1 = {DEFAULT_ROBOT.l1:g} m)</caption>"
        "<thead><tr><th scope='col'>case</th><th scope='col'>columns of Y</th>"
        f"<th scope='col'>numerical rank</th></tr></thead><tbody>{body}</tbody></table>"
        f"<p>{html.escape(m['discussion'])}</p></div>"
    )


def independent() -> str:
    """The trajectory parameters h does not depend on, as inline math."""
    names = ex2.independent_of()
    return ", ".join(mathml(sp.latex(SYMBOLS[n]), "inline") for n in names)


def resolve(kind: str, key: str, display: bool) -> str:
    """HTML for one placeholder; PlaceholderError if no solver provides it."""
    if kind == "math":
        return math(key, display)
    if kind == "independent" and key == "ex2":
        return independent()
    block = {"diff": diff, "remark": remark, "minimality": lambda k: minimality() if k == "ex1" else None}
    if kind not in block:
        raise PlaceholderError(f"unknown placeholder kind {kind!r} in {{{{{kind}:{key}}}}}")
    if not display:
        raise PlaceholderError(f"{{{{{kind}:{key}}}}} must stand on a line of its own")
    out = block[kind](key)
    if out is None:
        raise PlaceholderError(f"unknown placeholder {{{{{kind}:{key}}}}}")
    return out
