"""Exam pages: /exams/ lists the exams of the content, /exams/<id>/ renders one through one pipeline.

Every exercise shows its statement, its robot's figure (from the kinematics), its solution by the
engine's type (steps and numbers, each number with its unit), answer boxes where the robot checker
has quantities, its robot's lab and the API call of its type; a type rplab lacks says what it needs.
Where exam.toml gives a part by an optional key (app.page.worked), the key's part stands in its place,
and an exercise with a lab is laid out beside it: the home page, /, is the seed exam so rendered.
"""

import json
from dataclasses import dataclass

from app import __version__, robots
from app.check import robot_quantities
from app.exams import types
from app.exams.format import Exam, Exercise, Mistake, Worked
from app.exams.solve import Solution, force_units, position_units
from app.page import worked
from app.page.examples import ORIGIN, Example
from app.page.mathdown import PlaceholderError
from app.page.robot_pages import (
    LAB_SHARED_URL,
    LAB_URL,
    _json_script,
    _snippet,
    alt_math,
    esc,
    formula,
    head,
)
from app.robot_figure import robot_figure
from app.robots import share
from app.robots.derivation import RobotModel
from app.robots.redundancy.solve import ACCELERATION_SCHEMES
from app.site import head_links, site_bar

HOME_EXAM = "2024-09-19"  # the exam of the site's home page, /
SCRIPTS = ("/static/page.js", "/static/robot-page.js", "/static/exam-page.js")


@dataclass(frozen=True)
class Solved:
    """What the route found for one exercise: its robot, model (if derived), solution or why none."""

    robot: robots.Description
    model: RobotModel | None
    solution: Solution | None
    refused: str | None = None


NO_KEYS = Worked(None, None, (), None, None)


def footer() -> str:
    return (
        '<footer><p><a href="/exams/">All exams</a> · <a href="/robots/">All robots</a> · '
        '<a href="/">The exam page</a> · <a href="/docs">JSON API</a> · every solution computed by '
        "rplab's engine from the robot's description.</p></footer></body></html>"
    )


def _number(value: float, unit: str) -> str:
    return f'<span class="number" data-value="{value!r}">{value:.6g}</span> {esc(unit)}'


def solution_table(solution: Solution, ident: str) -> str:
    rows = "".join(
        f"<tr><th scope='row'>{esc(row.label)}</th><td>"
        + ", ".join(_number(v, u) for v, u in zip(row.values, row.units, strict=True))
        + "</td></tr>"
        for row in solution.rows
    )
    notes = "".join(f"<p class='note'>{esc(n)}</p>" for n in solution.notes)
    return (
        f'<div class="table-box"><table class="exam-solution" id="{ident}-numbers"><caption>The engine\'s '
        "answer (SI units)</caption><thead><tr><th scope='col'>quantity</th><th scope='col'>value</th>"
        f"</tr></thead><tbody>{rows}</tbody></table></div>{notes}"
    )


def _robot_spec(ex: Exercise) -> str | dict:
    return ex.robot


def _answer_forms(ex: Exercise, d: robots.Description, m: RobotModel, ident: str) -> str:
    """Boxes for the asked quantities, judged by POST /api/check with this exercise's robot."""
    assert isinstance(ex.parameters, types.DynamicModel)
    if not ex.parameters.asked:
        return ""
    if isinstance(ex.robot, str):
        attr, data = f'data-robot="{esc(ex.robot)}"', ""
    else:
        attr, data = f'data-robot-json="{ident}-robot"', _json_script(f"{ident}-robot", d.source)
    table = robot_quantities(m)
    uses = ", ".join([*(s.name for s in (*m.q, *m.dq, *m.ddq)), *d.values])
    forms = []
    for name in ex.parameters.asked:
        symbol, meaning, _ = table[name]
        box = f"{ident}-ans-{name}"
        forms.append(
            f'<form class="answer" {attr} data-quantity="{esc(name)}" novalidate>'
            f'<label for="{box}">{alt_math(symbol, name)} <span class="meaning">{esc(meaning)}</span></label>'
            f'<div class="answer-row"><input id="{box}" name="answer" type="text" autocomplete="off" '
            f'autocapitalize="off" spellcheck="false" aria-describedby="{ident}-uses {box}-fb">'
            '<button type="submit">Check</button></div>'
            f'<output id="{box}-fb" class="feedback" aria-live="polite"></output></form>'
        )
    return (
        f'<h3 id="{ident}-check-h">Check your answer</h3>'
        f'<p class="uses" id="{ident}-uses">Type an expression in plain text; it may use: '
        f"<code>{esc(uses)}</code></p>"
        f'<div class="answers">{"".join(forms)}</div>{data}'
        "<noscript><p>Checking answers needs JavaScript; the same checker answers "
        "<code>POST /api/check</code>.</p></noscript>"
    )


def _command_forms(ex: Exercise, d: robots.Description, ident: str) -> str:
    """Boxes for the command's components, judged by POST /api/check with this exercise's body."""
    scheme = ex.parameters.model_dump().get("scheme") if ex.parameters is not None else None
    if scheme == "min-torque":
        key, tex, units = "tau", r"\tau", {"R": "N m", "P": "N"}
    elif scheme in ACCELERATION_SCHEMES:
        key, tex, units = "ddq", r"\ddot{q}", {"R": "rad/s²", "P": "m/s²"}
    else:
        key, tex, units = "dq", r"\dot{q}", {"R": "rad/s", "P": "m/s"}
    forms = []
    for i, joint in enumerate(d.joint_types, start=1):
        name, box = f"{key}{i}", f"{ident}-ans-{key}{i}"
        forms.append(
            f'<form class="answer" data-redundancy-json="{ident}-body" data-quantity="{name}" novalidate>'
            f'<label for="{box}">{alt_math(f"{tex}_{{{i}}}", name)} <span class="meaning">joint {i} '
            f"[{esc(units[joint])}]</span></label>"
            f'<div class="answer-row"><input id="{box}" name="answer" type="text" inputmode="decimal" '
            f'autocomplete="off" autocapitalize="off" spellcheck="false" aria-describedby="{ident}-uses {box}-fb">'
            '<button type="submit">Check</button></div>'
            f'<output id="{box}-fb" class="feedback" aria-live="polite"></output></form>'
        )
    return (
        f'<h3 id="{ident}-check-h">Check your answer</h3>'
        f'<p class="uses" id="{ident}-uses">Type each component as a number (four decimals are enough) or '
        "a constant expression such as <code>-sqrt(2)/4</code>; a wrong one is told which usual mistake "
        "it matches.</p>"
        f'<div class="answers">{"".join(forms)}</div>'
        "<noscript><p>Checking answers needs JavaScript; the same checker answers "
        "<code>POST /api/check</code>.</p></noscript>"
    )


def _condition_forms(ex: Exercise, ident: str) -> str:
    """A box for the gain condition of motor-side PD on elastic joints, judged by POST /api/check."""
    body = _api_body(ex)
    condition = {
        "kind": "elastic-joints-pd",
        **{k: body[k] for k in ("robot", "values", "K", "gravity", "ranges") if body.get(k) is not None},
    }
    box = f"{ident}-ans-Kp_min"
    return (
        f'<h3 id="{ident}-check-h">Check your answer</h3>'
        f'<p class="uses" id="{ident}-uses">For which gains does the proof hold? Type the condition on a '
        "gain K<sub>P</sub> = k<sub>P</sub> I as an inequality, e.g. <code>Kp &gt; 2*alpha</code> "
        "(<code>alpha</code> bounds ‖∂g/∂q‖, <code>K1</code>.. are the stiffnesses, in N m/rad).</p>"
        f'<div class="answers"><form class="answer" data-condition-json="{ident}-condition" '
        'data-quantity="Kp_min" novalidate>'
        f'<label for="{box}">{alt_math("k_P", "kp")} <span class="meaning">the smallest gain of '
        "K<sub>P</sub> = k<sub>P</sub> I the condition allows [N m/rad]</span></label>"
        f'<div class="answer-row"><input id="{box}" name="answer" type="text" autocomplete="off" '
        f'autocapitalize="off" spellcheck="false" aria-describedby="{ident}-uses {box}-fb">'
        '<button type="submit">Check</button></div>'
        f'<output id="{box}-fb" class="feedback" aria-live="polite"></output></form></div>'
        f"{_json_script(f'{ident}-condition', condition)}"
        "<noscript><p>Checking answers needs JavaScript; the same checker answers "
        "<code>POST /api/check</code>.</p></noscript>"
    )


def _api_body(ex: Exercise) -> dict:
    body: dict = {"robot": _robot_spec(ex)}
    if ex.parameters is not None and not isinstance(ex.parameters, types.DynamicModel):
        body |= ex.parameters.body()
    return body


def _lab_url(ex: Exercise, d: robots.Description) -> str:
    if isinstance(ex.robot, str):
        return f"{LAB_URL}{ex.robot}/"
    return LAB_SHARED_URL + share.encode(d)


def _solution_body(ex: Exercise, solved: Solved, ident: str) -> str:
    if solved.refused is not None:
        return f'<p class="error-message" role="alert">rplab could not solve this request: {esc(solved.refused)}</p>'
    if ex.type == "dynamic-model" and solved.model is not None:
        m = solved.model
        shown = "".join(formula(m.steps[k], f"{ident}-{k}") for k in ("M", "c", "g"))
        return (
            "<p>τ = M(q) q̈ + c(q, q̇) + g(q), derived with sympy from the Lagrangian (every unit SI: "
            "rad and m, N m and N). The whole derivation, Y and a minimal a are on the robot's page.</p>"
            + shown
        )
    if ex.type == "dynamic-model":
        return (
            "<p>This robot is too large to derive symbolically on request; its M, c and g are computed "
            "numerically by Newton–Euler in its lab and by <code>POST /api/robots/dynamics</code>.</p>"
        )
    if solved.solution is not None and ex.type == "contact-force-control" and solved.model is not None:
        # the law needs J(q) (and its derivative): the robot's own, as its derivation gives it
        return formula(solved.model.steps["J"], f"{ident}-J") + solution_table(solved.solution, ident)
    if solved.solution is not None:
        return solution_table(solved.solution, ident)
    route = types.ENGINE[ex.type][1]
    d = solved.robot
    velocity = [u + "/s" for u in position_units(d)]
    units = {"dq": velocity, "ddq": [u + "²" for u in velocity], "tau": list(force_units(d))}
    return (
        f"<p>rplab solves this type at <code>{esc(route)}</code>; opening this solution sends it the "
        "call shown below (SI units):</p>"
        f'<div class="computed" id="{ident}-computed" aria-live="polite" data-route="{esc(route)}" '
        f'data-body="{ident}-body" data-units="{esc(json.dumps(units))}"></div>'
        f"{_json_script(f'{ident}-body', _api_body(ex))}"
        "<noscript><p>Showing this answer needs JavaScript; the call below gives it.</p></noscript>"
    )


def _heading(ex: Exercise, ident: str, beside: bool) -> str:
    if beside:
        return f'<h2 id="{ident}-h"><span class="exno">Exercise {esc(ex.id)}</span> {esc(ex.title)}</h2>'
    return f'<h2 id="{ident}-h">Exercise {esc(ex.id)}: {esc(ex.title)}</h2>'


def engine_needed(w: Worked) -> bool:
    """Whether a part of the exercise is left to the engine's type (a key not given)."""
    return None in (w.solution, w.figure, w.call, w.lab) or not w.answers


def exercise_section(ex: Exercise, solved: Solved | None, figure: bool = True) -> str:
    """One exercise: each part by its key where exam.toml gives one, else by the engine's type."""
    w = ex.worked or NO_KEYS
    # beside its lab, the section is what the page's script reads (section.exercise#ex<id>)
    beside = w.lab is not None
    ident = anchor(ex)
    try:
        statement = worked.render(ex.statement)
    except PlaceholderError as error:
        statement = f'<p class="error-message" role="alert">{esc(error)}</p>'
    # a worked solution carries its own notes on the printed one, at their formulas
    errata = (
        f'<aside class="errata" aria-label="Notes on the printed solution of exercise {esc(ex.id)}">'
        "<h3>Notes on the printed solution</h3><ul>"
        + "".join(f"<li>{esc(e)}</li>" for e in ex.errata)
        + "</ul></aside>"
        if ex.errata and w.solution is None
        else ""
    )
    heading = _heading(ex, ident, beside)
    drawing = "" if w.figure is None else worked.figure(w.figure)
    if solved is not None and w.figure is None:
        d, m = solved.robot, solved.model
        drawing = (
            f'<figure class="robot-figure">{robot_figure(d, m, f"{ident}-fig")}<figcaption>{esc(d.name)} '
            f"({esc(d.joint_types)}), drawn from its kinematics.</figcaption></figure>"
            if figure
            else f'<p class="same-robot">The robot of the exercise above: {esc(d.name)}.</p>'
        )
    if engine_needed(w) and (not ex.solvable or solved is None):
        about = types.NOT_YET.get(ex.type, "")
        return (
            f'<section class="exam-exercise" id="{ident}" aria-labelledby="{ident}-h">{heading}'
            f'<div class="statement">{statement}</div>{drawing}'
            f'<p class="not-yet" role="note"><strong>Not yet solvable by rplab</strong> — needs '
            f"<code>{esc(ex.type)}</code>: {esc(about)}.</p>{errata}</section>"
        )
    if w.solution is not None:
        solution = worked.render(w.solution)
    else:
        assert solved is not None  # the engine's part: solved, or the section above says why not
        solution = _solution_body(ex, solved, ident)
    reading = (
        f'<div class="statement">{statement}</div>{drawing}'
        f'<details class="solution" id="{ident}-solution"><summary>Show the solution</summary>'
        f'<div class="solution-body">{solution}</div></details>'
        + _checks(ex, solved, ident)
        + ("" if beside or solved is None else _lab_link(ex, solved.robot))
        + _code(ex, ident)
        + errata
    )
    if beside:
        return (
            f'<section class="exercise" id="{ident}" aria-labelledby="{ident}-h" data-exercise="{esc(ex.id)}">'
            f'{heading}<div class="layout"><div class="reading">{reading}</div>'
            f"{worked.lab_aside(ex.id, w.lab)}</div></section>"
        )
    return f'<section class="exam-exercise" id="{ident}" aria-labelledby="{ident}-h">{heading}{reading}</section>'


def _checks(ex: Exercise, solved: Solved | None, ident: str) -> str:
    """The answer boxes: of the named quantities, else of the engine's type where it has some."""
    if ex.worked is not None and ex.worked.answers:
        return worked.answers_section(ex.id, ex.worked.answers, ident)
    if solved is None or solved.refused is not None:
        return ""
    if ex.type == "dynamic-model" and solved.model is not None:
        return _answer_forms(ex, solved.robot, solved.model, ident)
    if ex.type == "redundancy":
        return _command_forms(ex, solved.robot, ident)
    if ex.type == "elastic-joints-pd":
        return _condition_forms(ex, ident)
    return ""


def _lab_link(ex: Exercise, d: robots.Description) -> str:
    robot_link = (
        f'<a href="/robots/{esc(ex.robot)}">the robot\'s page</a> · ' if isinstance(ex.robot, str) else ""
    )
    return (
        f'<p class="lab-link">{robot_link}<a href="{esc(_lab_url(ex, d))}">Open this robot\'s 3D lab</a></p>'
    )


def _code(ex: Exercise, ident: str) -> str:
    """The call from code: the documented example named, else the type's route with this exercise."""
    if ex.worked is not None and ex.worked.call is not None:
        return worked.code_section(ex.id, ex.worked.call, ident)
    route = types.ENGINE[ex.type][1]
    call = Example(0, "", route, _api_body(ex))
    return (
        f'<h3 id="{ident}-api-h">From code: <code>POST {esc(route)}</code></h3>'
        f"{_snippet(f'{ident}-curl', 'curl', call.curl())}"
    )


def anchor(ex: Exercise) -> str:
    """The id of an exercise's section: beside its lab, the one the page's script and links use."""
    return f"ex{ex.id}" if ex.worked is not None and ex.worked.lab is not None else f"ex-{ex.id}"


def _sections(exam: Exam, solved: dict[str, Solved]) -> str:
    parts, drawn = [], None
    for ex in exam.exercises:
        got = solved.get(ex.id)
        # a robot is drawn where it first appears, not again for each exercise on it
        key = None if got is None else got.robot.key
        parts.append(exercise_section(ex, got, figure=key != drawn))
        drawn = key if key is not None else drawn
    return "".join(parts)


def _toc(exam: Exam) -> str:
    items = "".join(
        f'<li><a href="#{anchor(ex)}"><span class="navno">{esc(ex.id)}</span> '
        f'<span class="navname">{esc(ex.short)}</span></a></li>'
        for ex in exam.exercises
    )
    return f'<nav aria-label="Exercises"><ol>{items}</ol></nav>'


def _intro(exam: Exam) -> str:
    return "" if exam.intro is None else f'<div class="intro">{worked.render(exam.intro)}</div>'


def exam_page(exam: Exam, solved: dict[str, Solved]) -> str:
    """/exams/<id>/: the metadata, then each exercise through its type."""
    about = "" if exam.subtitle is None else f"{esc(exam.subtitle)} · "
    return (
        head(f"{exam.title} · rplab", scripts=SCRIPTS)
        + '<a class="skip" href="#main">Skip to the exercises</a>'
        + site_bar("/exams/")
        + '<header class="site"><div class="site-inner">'
        + '<nav class="crumbs" aria-label="Pages"><a href="/exams/">All exams</a> · '
        + '<a href="/robots/">All robots</a></nav>'
        + f"<h1>{esc(exam.title)} <span>{about}{esc(exam.course)} · {exam.date.isoformat()} · "
        + f"{len(exam.exercises)} exercises</span></h1>{_intro(exam)}</div>"
        + f"{_toc(exam)}</header>"
        + '<main id="main"><div class="reading">'
        + _sections(exam, solved)
        + "</div></main>"
        + footer()
    )


def home_page(exam: Exam, solved: dict[str, Solved]) -> str:
    """/: the site's own exam, each exercise beside its lab, through the same sections as every exam."""
    day = f"{exam.date:%B} {exam.date.day}, {exam.date.year}"
    about = exam.subtitle or exam.title
    return (
        '<!doctype html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{esc(exam.course)}, {day}: {esc(about)}</title>"
        f"{head_links()}"
        '<link rel="stylesheet" href="/static/page.css">'
        f'<script type="module" src="/static/page.js" data-origin="{ORIGIN}"></script>'
        # Without JavaScript the lab's "starts while you read" would stay for good: the noscript says why.
        "<noscript><style>.lab-idle{display:none}</style></noscript>"
        "</head><body>"
        '<a class="skip" href="#main">Skip to the exercises</a>'
        f"{site_bar('/')}"
        '<header class="site"><div class="site-inner">'
        f"<h1>{esc(exam.course)} · {day} <span>{esc(about)}, exercise by exercise</span></h1>"
        f"{_intro(exam)}</div>{_toc(exam)}</header>"
        f'<main id="main">{_sections(exam, solved)}</main>'
        f'<footer><p>rplab {__version__} · <a href="/docs">JSON API</a> · every formula derived '
        f"with sympy from the Lagrangian of {esc(about)}.</p></footer>"
        "</body></html>"
    )


def exams_index(exams: list[Exam], broken: dict[str, list[Mistake]]) -> str:
    """/exams/: every exam of the content, newest first, and any folder that does not read."""
    items = "".join(
        f'<li><h2><a href="/exams/{esc(e.id)}/">{esc(e.title)}</a></h2>'
        f"<p>{esc(e.course)} · {e.date.isoformat()} · {len(e.exercises)} exercises, "
        f"{sum(x.solvable for x in e.exercises)} solvable by rplab</p></li>"
        for e in sorted(exams, key=lambda e: e.date, reverse=True)
    )
    bad = "".join(
        f"<li><code>{esc(name)}</code>: {len(found)} mistake(s); <code>rplab exam check</code> names them</li>"
        for name, found in broken.items()
    )
    return (
        head("Exams · rplab", scripts=("/static/page.js",))
        + '<a class="skip" href="#main">Skip to the exams</a>'
        + site_bar("/exams/")
        + '<header class="site"><div class="site-inner">'
        + '<nav class="crumbs" aria-label="Pages"><a href="/robots/">All robots</a></nav>'
        + "<h1>Exams <span>each one a folder of content: statements, robot and exercise types, "
        + "solved by rplab's engine</span></h1></div></header>"
        + f'<main id="main"><ul class="exam-list">{items}</ul>'
        + (
            f'<section aria-labelledby="bad-h"><h2 id="bad-h">Folders with mistakes</h2><ul>{bad}</ul></section>'
            if bad
            else ""
        )
        + "</main>"
        + footer()
    )


def error_page(title: str, lines: list[str], status_note: str = "") -> str:
    return (
        head(f"{title} · rplab", scripts=())
        + site_bar("/exams/")
        + f'<header class="site"><div class="site-inner"><h1>{esc(title)}</h1></div></header>'
        + '<main id="main"><ul class="error-message" role="alert">'
        + "".join(f"<li>{esc(line)}</li>" for line in lines)
        + f"</ul>{esc(status_note)}<p><a href='/exams/'>All exams</a></p></main>"
        + footer()
    )
