"""The variant pages: /variants/{template}/{seed} like the exam page, and /practice/.

An adapter: the statement, questions and solution come from app.variants; answers are checked
by POST /api/variants/{template}/{seed}/grade. Progress in practice mode stays in the browser.
"""

import html
from functools import lru_cache

import sympy as sp
from fastapi import APIRouter, HTTPException, Path, Request
from fastapi.responses import HTMLResponse

from app import __version__, robots
from app.page.robot_pages import lab_aside
from app.robot_figure import robot_figure
from app.services.access import answers_shown
from app.services.lab_address import page_path
from app.site import head_links, site_bar
from app.steps import mathml
from app.variants import families as fam
from app.variants.figure_file import figure_pose
from app.variants.hint import typing_hint
from app.variants.variant import MAX_SEED, TEMPLATES, Variant, robot_description, variant

router = APIRouter(include_in_schema=False)


def _head(title: str, place: str = "/practice/", skip: str = "Skip to the exercise") -> str:
    return (
        '<!doctype html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{html.escape(title)}</title>"
        f'{head_links()}<link rel="stylesheet" href="/static/page.css">'
        '<link rel="stylesheet" href="/static/robots.css">'
        '<script type="module" src="/static/variants.js"></script></head><body>'
        f'<a class="skip" href="#main">{skip}</a>{site_bar(place)}'
    )


def _foot() -> str:
    return (
        f'<footer><p>rplab {__version__} · <a href="/practice/">Practice</a> · <a href="/">The exam</a> · '
        '<a href="/docs">JSON API</a> · every answer derived with sympy from the Lagrangian.</p></footer></body></html>'
    )


def _question(v: Variant, i: int) -> str:
    q = v.questions[i]
    ident = f"ans-{q.name}"
    uses = ", ".join(s.name for s in q.variables) or f"a number, in {q.unit}"
    return (
        f'<form class="answer" data-quantity="{q.name}" action="#v-check-h" novalidate>'
        f'<label for="{ident}">{mathml(q.symbol, "inline")} <span class="meaning">'
        f"{html.escape(q.meaning)} ({html.escape(q.unit)})</span></label>"
        f'<div class="answer-row"><input id="{ident}" name="answer" type="text" autocomplete="off" '
        f'autocapitalize="off" spellcheck="false" aria-describedby="{ident}-uses {ident}-fb">'
        '<button type="submit">Check</button></div>'
        f'<p class="uses" id="{ident}-uses">may use: <code>{html.escape(uses)}</code></p>'
        f'<output id="{ident}-fb" class="feedback" aria-live="polite"></output></form>'
    )


def _solution(v: Variant) -> str:
    rows = []
    for q in v.questions:
        value = f" ≈ {q.value:.6g} {html.escape(q.unit)}" if q.value is not None else ""
        rows.append(f"<p>{mathml(f'{q.symbol} = {sp.latex(q.expr)}', 'inline')}{value}</p>")
    return "".join(rows)


def figure(v: Variant) -> str:
    """The variant's robot drawn from its own kinematics (its family's DH table, the variant's lengths)."""
    d = robots.robot(robot_description(v))
    q, where = figure_pose(v, d)
    return (
        f'<figure class="robot-figure">{robot_figure(d, fam.model(v.robot), "v-fig", q)}'
        f"<figcaption>The {html.escape(d.joint_types)} robot of this variant, drawn from its kinematics "
        f"with the variant's numbers, {where} (frame origins, centres of mass, tool).</figcaption></figure>"
    )


def lab_url(v: Variant) -> str:
    """The robot lab of the variant's robot: the description, with the variant's numbers, in the path."""
    return page_path(robot_description(v))


@lru_cache(maxsize=256)
def variant_page_of(template: str, seed: int, practice: bool, lab: bool, answers: bool = True) -> str:
    """The page of variant (template, seed), kept: the figure and the lab's address take a description."""
    return variant_page(variant(template, seed), practice, lab, answers)


def variant_page(v: Variant, practice: bool, lab: bool = True, answers: bool = True) -> str:
    """A variant as the exam page shows an exercise: statement, figure, answer fields, the solution
    hidden, and beside it the 3D lab of its robot with the variant's numbers.

    Without `answers` (exam mode, not the lecturer) the page holds neither the solution nor the lab
    of the variant's robot, which shows its M(q), c and g at the variant's numbers."""
    t = TEMPLATES[v.template]
    forms = "".join(_question(v, i) for i in range(len(v.questions)))
    hidden = " hidden" if practice else ""
    solution = (
        f'<details class="solution" id="v-solution"{hidden}><summary>Show the solution</summary>'
        f'<div class="solution-body">{_solution(v)}</div></details>'
        if answers
        else ""
    )
    return (
        _head(f"{t.title} — variant {v.seed}", "/practice/" if practice else "/variants/")
        + '<header class="site"><div class="site-inner">'
        f"<h1>{html.escape(t.title)} <span>variant {v.seed} · robot {html.escape(v.robot)}</span></h1>"
        "</div></header>"
        f'<main id="main"><section class="exercise" aria-labelledby="v-h" data-template="{v.template}" '
        f'data-seed="{v.seed}" data-practice="{int(practice)}">'
        f'<h2 id="v-h">{html.escape(t.title)}</h2><div class="layout"><div class="reading">'
        f'<div class="statement"><p>{html.escape(v.statement)}</p></div>'
        f"{figure(v)}"
        '<section class="check" aria-labelledby="v-check-h"><h3 id="v-check-h">Your answers</h3>'
        '<p class="hint">Plain text, for example <code>2*q2^2 + 0.5*cos(q1)</code>, <code>sqrt(2)</code>, '
        "<code>pi</code>; decimals are read exactly. Numbers are right within 0.1 %. "
        f"{html.escape(typing_hint(s.name for q in v.questions for s in q.variables))}</p>"
        f'<div class="answers">{forms}</div>'
        "<noscript><p>Checking needs JavaScript; the same grader answers "
        f"<code>POST /api/variants/{v.template}/{v.seed}/grade</code>.</p></noscript></section>"
        f"{solution}"
        f'<p><a href="/practice/">Practice: another exercise</a></p></div>'
        f"{lab_aside(lab_url(v) if lab else None) if answers else ''}</div></section></main>" + _foot()
    )


@router.get("/variants/{template}/{seed}", response_class=HTMLResponse)
def variant_html(
    request: Request,
    template: str = Path(max_length=8),
    seed: int = Path(ge=0, le=MAX_SEED),
    practice: bool = False,
):
    """The page of one variant (with the robot lab when this server runs the 3D lab)."""
    if template not in TEMPLATES:
        raise HTTPException(status_code=404, detail=f"unknown template; templates: {', '.join(TEMPLATES)}")
    lab = bool(request.app.state.settings.lab)
    answers = answers_shown(request)
    # In exam mode the same address is two pages (the lecturer's, the students'): no cache keeps either.
    headers = {"Cache-Control": "no-store"} if request.app.state.settings.exam else {}
    return HTMLResponse(variant_page_of(template, seed, practice, lab, answers), headers=headers)


@router.get("/practice/", response_class=HTMLResponse)
def practice_html():
    """Draw a fresh variant of a chosen exercise type; progress is kept in this browser only."""
    options = "".join(f'<option value="{t.name}">{html.escape(t.title)}</option>' for t in TEMPLATES.values())
    return HTMLResponse(
        _head("Practice: a fresh exercise")
        + '<header class="site"><div class="site-inner"><h1>Practice <span>a fresh variant of an exam exercise'
        "</span></h1></div></header>"
        '<main id="main"><section class="exercise" aria-labelledby="p-h"><h2 id="p-h">Draw an exercise</h2>'
        '<form id="practice" class="answer"><label for="template">Exercise type</label>'
        f'<div class="answer-row"><select id="template" name="template">{options}</select>'
        '<button type="submit">New exercise</button></div></form>'
        '<h2 id="progress-h">Your progress (kept in this browser only)</h2>'
        '<ul id="progress" aria-labelledby="progress-h"><li>No exercise solved yet.</li></ul>'
        '<button type="button" id="reset-progress">Reset progress</button>'
        "</section></main>" + _foot()
    )


def variants_index() -> str:
    """Every exercise type: what it asks, one variant to open, practice, and the lecturer's exports."""
    rows = []
    for t in TEMPLATES.values():
        name = html.escape(t.name)
        rows.append(
            f'<section aria-labelledby="t-{name}"><h3 id="t-{name}">{html.escape(t.title)}</h3>'
            f"<p>{html.escape(t.task)}</p><p>Robots: {html.escape(', '.join(t.families))}.</p>"
            f'<ul><li><a href="/variants/{name}/1">Variant 1</a> (any seed 0–{MAX_SEED} is a variant: '
            f"<code>/variants/{name}/SEED</code>)</li>"
            f'<li><a href="/variants/{name}/1?practice=true">Practise it</a> (solution hidden)</li>'
            f'<li>For a quiz: <a href="/api/export/moodle?template={name}&amp;seeds=1-20">Moodle XML, '
            f'seeds 1–20</a> · <a href="/api/export/prairielearn?template={name}&amp;seeds=1-20">'
            "PrairieLearn questions (zip), seeds 1–20</a></li></ul></section>"
        )
    return (
        _head("Exam variants · rplab", "/variants/", "Skip to the variants")
        + '<header class="site"><div class="site-inner"><h1>Exam variants <span>each exercise type of '
        "the exam on other robots and numbers, one per seed</span></h1></div></header>"
        '<main id="main"><section class="exercise" aria-labelledby="v-list-h">'
        '<h2 id="v-list-h">The exercise types</h2>'
        "<p>A variant is fixed by its type and its seed: the same address gives the same robot, numbers "
        "and answers on any machine. Every answer is derived from the variant's own robot. Answers are "
        'typed as on the exam page (<a href="/checker/">what the checker accepts</a>).</p>'
        f"{''.join(rows)}</section></main>" + _foot()
    )


@router.get("/variants/", response_class=HTMLResponse)
def variants_html() -> HTMLResponse:
    """The exercise types, with a variant of each, practice and the exports."""
    return HTMLResponse(variants_index())
