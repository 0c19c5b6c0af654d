"""A worked exercise's own parts, from its optional keys in exam.toml: the solution written out (its
placeholders resolved from the solvers), a drawn figure, answer boxes of the exam's checker, a
documented example call and the lab beside it; and the mistakes of those keys, by file, line and field.
"""

import tomllib
from functools import lru_cache

from app.exams import format
from app.exams.format import EXAM_FILE, Exam, Mistake
from app.figures import FIGURE_NAMES, named_figure
from app.page.examples import examples
from app.page.mathdown import BLOCK_LINE, PLACEHOLDER, PlaceholderError, make_renderer
from app.page.placeholders import resolve
from app.page.robot_pages import _snippet, esc
from app.page.spoken import mathml, spoken
from app.quantities import quantities
from app.services.lab_page import LAB_TITLES, lab_version

# A folder's check and its render resolve the same placeholders: each one's MathML is made once.
resolved = lru_cache(maxsize=1024)(resolve)
render = make_renderer(resolved)
# The labs a worked exercise may show beside it: one per exercise of the seed exam.
LABS = tuple(f"/lab/{name}/" for name in LAB_TITLES if name != "all")


def figure(name: str) -> str:
    """A drawn figure and its caption."""
    svg, caption = named_figure(name)
    return f'<figure class="robot-figure">{svg}<figcaption>{esc(caption)}</figcaption></figure>'


def answers_section(ex_id: str, names: tuple[str, ...], ident: str) -> str:
    """'Check your answer': one field per named quantity, posting to /api/check."""
    forms = []
    for q in (quantities()[name] for name in names):
        box = f"ans-{q.name}"
        uses = ", ".join(q.symbols) or "numbers only"
        # The symbol is read out as text (the MathML beside it is for the eye).
        forms.append(
            # Without JavaScript the form reloads the page: back at this exercise's answers, not at the top.
            f'<form class="answer" data-exercise="{q.exercise}" data-quantity="{q.name}" '
            f'action="#{ident}-check-h" novalidate>'
            f'<label for="{box}"><span class="sr">{esc(spoken(q.symbol))}: </span>'
            f'<span aria-hidden="true">{mathml(q.symbol, "inline")}</span> <span class="meaning">'
            f"{esc(q.meaning)}</span></label>"
            f'<div class="answer-row"><textarea id="{box}" name="answer" rows="1" autocomplete="off" '
            f'autocapitalize="off" spellcheck="false" aria-describedby="{box}-uses {box}-fb">'
            f'</textarea><button type="submit">Check</button></div>'
            f'<p class="uses" id="{box}-uses">may use: <code>{esc(uses)}</code></p>'
            f'<output id="{box}-fb" class="feedback" aria-live="polite"></output></form>'
        )
    return (
        f'<section class="check" aria-labelledby="{ident}-check-h">'
        f'<h3 id="{ident}-check-h">Check your answer<span class="sr"> (Exercise {esc(ex_id)})</span></h3>'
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


def code_section(ex_id: str, route: str, ident: str) -> str:
    """'Use it from code': the documented example of a route as curl and Python."""
    ex = next(e for e in examples().values() if e.path == route)
    return (
        f'<section class="code" aria-labelledby="{ident}-code-h">'
        f'<h3 id="{ident}-code-h">Use it from code<span class="sr"> (Exercise {esc(ex_id)})</span></h3>'
        f"<p><code>POST {ex.path}</code> returns {esc(ex.summary)} (SI units; every route "
        'is listed at <a href="/docs">/docs</a>).</p>'
        f"{_snippet(f'{ident}-curl', 'curl', ex.curl())}{_snippet(f'{ident}-python', 'Python', ex.python())}"
        "</section>"
    )


def lab_aside(ex_id: str, url: str) -> str:
    """The lab of an exercise, loaded by the page's script only while the exercise is read."""
    # Versioned: the browser keeps the lab page for good and never fetches it twice.
    versioned = f"{url}?v={lab_version(url)}"
    return (
        f'<aside class="lab" aria-label="3D lab of Exercise {esc(ex_id)}">'
        f'<div class="lab-frame"><iframe title="3D lab of Exercise {esc(ex_id)}" data-src="{versioned}" '
        'loading="lazy" allow="fullscreen"></iframe>'
        '<p class="lab-idle">The lab starts while you read this exercise.</p>'
        "<noscript><p class='lab-nojs'>The 3D lab needs JavaScript, which is off in this browser: "
        "turn it on to see the robot move. Statements, figures and solutions need none.</p></noscript></div>"
        f'<p class="lab-link"><a href="{url}" target="_blank" rel="noopener">Open the lab of Exercise '
        f"{esc(ex_id)} in its own tab</a></p></aside>"
    )


def mistakes(exam: Exam) -> list[Mistake]:
    """What the optional keys name that rplab lacks, and every placeholder of its Markdown that does not
    resolve, each at its file, line and field."""
    text = (exam.folder / EXAM_FILE).read_text(encoding="utf-8")
    data = tomllib.loads(text)
    out = _placeholder_mistakes(exam.intro, data.get("intro"), "intro")
    for i, (ex, raw) in enumerate(zip(exam.exercises, data["exercise"], strict=True)):
        where = ("exercise", i)
        out += _placeholder_mistakes(ex.statement, raw["statement"], format._dotted((*where, "statement")))
        w = ex.worked
        if w is None:
            continue
        if w.solution is not None:
            out += _placeholder_mistakes(w.solution, raw["solution"], format._dotted((*where, "solution")))
        if w.figure is not None and w.figure not in FIGURE_NAMES:
            rule = f"unknown figure {w.figure!r}: {', '.join(FIGURE_NAMES)}"
            out.append(format._at(text, (*where, "figure"), rule))
        for name in w.answers:
            if name not in quantities():
                rule = f"unknown quantity {name!r}: {', '.join(quantities())}"
                out.append(format._at(text, (*where, "answers"), rule))
        routes = [e.path for e in examples().values()]
        if w.call is not None and w.call not in routes:
            rule = f"no example call of {w.call!r}: {', '.join(routes)}"
            out.append(format._at(text, (*where, "call"), rule))
        if w.lab is not None and w.lab not in LABS:
            out.append(format._at(text, (*where, "lab"), f"no lab {w.lab!r}: {', '.join(LABS)}"))
    return out


def _placeholder_mistakes(markdown: str | None, file: str | None, field: str) -> list[Mistake]:
    """Each placeholder of a Markdown file that names no step, difference or remark, at its line."""
    if markdown is None or file is None:
        return []
    out = []
    for number, line in enumerate(markdown.splitlines(), start=1):
        display = BLOCK_LINE.match(line.strip()) is not None
        for found in PLACEHOLDER.finditer(line):
            try:
                resolved(found.group(1), found.group(2), display)
            except PlaceholderError as error:
                out.append(Mistake(file, number, field, str(error)))
    if not out:
        try:
            render(markdown)
        except PlaceholderError as error:  # a placeholder where its kind may not stand (inline, display)
            out.append(Mistake(file, 1, field, str(error)))
    return out
