"""The exam page's HTML: header, navigation and one section per exercise."""

import html
from pathlib import Path

from app import ROOT, __version__
from app.figures import exercise_figure
from app.page.examples import ORIGIN, examples
from app.page.mathdown import make_renderer
from app.page.placeholders import resolve
from app.page.spoken import mathml, spoken
from app.quantities import quantities
from app.services.lab_page import lab_version
from app.site import head_links, site_bar

CONTENT = ROOT / "content"
EXERCISES = (1, 2, 3, 4, 5)
# Short names for the navigation bar.
NAV_NAMES = {
    1: "Dynamic model",
    2: "Momentum integral",
    3: "Optimal velocity",
    4: "Force control",
    5: "Minimum time",
}


def _read(name: str) -> str:
    return (CONTENT / name).read_text(encoding="utf-8")


def split_title(markdown: str, path: Path | str) -> tuple[str, str]:
    """The '# Title' first line of a statement and the rest."""
    first, _, rest = markdown.partition("\n")
    if not first.startswith("# "):
        raise ValueError(f"{path} must start with a '# Title' line")
    return first[2:].strip(), rest


def _check_section(n: int) -> str:
    """'Check your answer': one field per key quantity of exercise n, posting to /api/check."""
    forms = []
    for q in (q for q in quantities().values() if q.exercise == n):
        ident = f"ans-{q.name}"
        uses = ", ".join(q.symbols) or "numbers only"
        # The symbol is read out as text (the MathML beside it is for the eye).
        forms.append(
            # Without JavaScript the form reloads the page: back at this exercise's answers, not at the top.
            f'<form class="answer" data-exercise="{n}" data-quantity="{q.name}" action="#ex{n}-check-h" novalidate>'
            f'<label for="{ident}"><span class="sr">{html.escape(spoken(q.symbol))}: </span>'
            f'<span aria-hidden="true">{mathml(q.symbol, "inline")}</span> <span class="meaning">'
            f"{html.escape(q.meaning)}</span></label>"
            f'<div class="answer-row"><textarea id="{ident}" name="answer" rows="1" autocomplete="off" '
            f'autocapitalize="off" spellcheck="false" aria-describedby="{ident}-uses {ident}-fb">'
            f'</textarea><button type="submit">Check</button></div>'
            f'<p class="uses" id="{ident}-uses">may use: <code>{html.escape(uses)}</code></p>'
            f'<output id="{ident}-fb" class="feedback" aria-live="polite"></output></form>'
        )
    return (
        f'<section class="check" aria-labelledby="ex{n}-check-h">'
        f'<h3 id="ex{n}-check-h">Check your answer<span class="sr"> (Exercise {n})</span></h3>'
        '<p class="hint">Type an expression in plain text, for example <code>m2*q2**2 + I1</code>, '
        "<code>sin(q1)</code>, <code>sqrt(b)</code>, <code>pi</code>; Enter checks it (Shift+Enter "
        "starts a new line). The checker compares it with the derivation, shows how it read your "
        "answer and tells you what differs. "
        '<a href="/checker/">What the checker accepts</a> (numbers, names, functions, '
        "products without <code>*</code>, Unicode).</p>"
        f'<div class="answers">{"".join(forms)}</div>'
        "<noscript><p>Checking answers needs JavaScript; the same checker answers "
        "<code>POST /api/check</code>.</p></noscript></section>"
    )


def _snippet(ident: str, language: str, code: str) -> str:
    return (
        f'<div class="snippet"><div class="snippet-head"><span>{language}</span>'
        f'<button type="button" class="copy" data-copy="{ident}" aria-label="Copy the {language} example">'
        f'Copy</button></div><pre><code id="{ident}" class="origin">{html.escape(code)}</code></pre></div>'
    )


def _code_section(n: int) -> str:
    """'Use it from code': the exercise's API route as curl and Python."""
    ex = examples()[n]
    return (
        f'<section class="code" aria-labelledby="ex{n}-code-h">'
        f'<h3 id="ex{n}-code-h">Use it from code<span class="sr"> (Exercise {n})</span></h3>'
        f"<p><code>POST {ex.path}</code> returns {html.escape(ex.summary)} (SI units; every route "
        'is listed at <a href="/docs">/docs</a>).</p>'
        f"{_snippet(f'ex{n}-curl', 'curl', ex.curl())}{_snippet(f'ex{n}-python', 'Python', ex.python())}"
        "</section>"
    )


def _lab(n: int) -> str:
    """The lab of exercise n, loaded by the page's script only while the exercise is read."""
    url = f"/lab/ex{n}/"
    # Versioned: the browser keeps the lab page for good and never fetches it twice.
    versioned = f"{url}?v={lab_version(url)}"
    return (
        f'<aside class="lab" aria-label="3D lab of Exercise {n}">'
        f'<div class="lab-frame"><iframe title="3D lab of Exercise {n}" data-src="{versioned}" loading="lazy" '
        'allow="fullscreen"></iframe>'
        '<p class="lab-idle">The lab starts while you read this exercise.</p>'
        "<noscript><p class='lab-nojs'>The 3D lab needs JavaScript, which is off in this browser: "
        "turn it on to see the robot move. Statements, figures and solutions need none.</p></noscript></div>"
        f'<p class="lab-link"><a href="{url}" target="_blank" rel="noopener">Open the lab of Exercise {n} '
        "in its own tab</a></p></aside>"
    )


def exercise_section(n: int, render) -> str:
    """One exercise: statement, figure, solution, answer fields, code, and its lab beside them."""
    title, statement = split_title(_read(f"ex{n}.md"), f"content/ex{n}.md")
    svg, caption = exercise_figure(n)
    return (
        f'<section class="exercise" id="ex{n}" aria-labelledby="ex{n}-h" data-exercise="{n}">'
        f'<h2 id="ex{n}-h"><span class="exno">Exercise {n}</span> {html.escape(title)}</h2>'
        '<div class="layout"><div class="reading">'
        f'<div class="statement">{render(statement)}</div>'
        f'<figure class="robot-figure">{svg}<figcaption>{html.escape(caption)}</figcaption></figure>'
        f'<details class="solution" id="ex{n}-solution"><summary>Show the solution</summary>'
        f'<div class="solution-body">{render(_read(f"ex{n}-solution.md"))}</div></details>'
        f"{_check_section(n)}{_code_section(n)}</div>{_lab(n)}</div></section>"
    )


def page() -> str:
    """The whole exam page, every formula from the solvers."""
    render = make_renderer(resolve)
    nav = "".join(
        f'<li><a href="#ex{n}"><span class="navno">{n}</span> <span class="navname">{NAV_NAMES[n]}</span></a></li>'
        for n in EXERCISES
    )
    sections = "".join(exercise_section(n, render) for n in EXERCISES)
    return (
        '<!doctype html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        "<title>Robotics 2, September 19, 2024: the RP robot</title>"
        f"{head_links()}"
        '<link rel="stylesheet" href="/static/page.css">'
        f'<script type="module" src="/static/page.js" data-origin="{ORIGIN}"></script>'
        # Without JavaScript the lab's "starts while you read" would stay for good: the noscript says why.
        "<noscript><style>.lab-idle{display:none}</style></noscript>"
        "</head><body>"
        '<a class="skip" href="#main">Skip to the exercises</a>'
        f"{site_bar('/')}"
        '<header class="site"><div class="site-inner">'
        "<h1>Robotics 2 · September 19, 2024 <span>the RP robot, exercise by exercise</span></h1>"
        f'<div class="intro">{render(_read("intro.md"))}</div></div>'
        f'<nav aria-label="Exercises"><ol>{nav}</ol></nav></header>'
        f'<main id="main">{sections}</main>'
        "<footer><p>rplab " + __version__ + ' · <a href="/docs">JSON API</a> · every formula derived '
        "with sympy from the Lagrangian of the RP robot.</p></footer>"
        "</body></html>"
    )
