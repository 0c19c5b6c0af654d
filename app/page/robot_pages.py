"""The robot workbench's pages: the gallery at /robots/ and one page per robot (a preset or a shared link).

Everything shown comes from the engine (app.robots): the figure from robots.skeleton,
every formula from the derived model's steps, the quantities from the checker's own table.
"""

import html
import json

from app import __version__, robots
from app.check import robot_quantities
from app.page.breaking import broken, entrywise
from app.page.examples import ORIGIN, Example
from app.robot_figure import robot_figure
from app.robots.derivation import RobotModel
from app.robots.description import INERTIA_KEYS, joint_symbols
from app.site import head_links, site_bar
from app.steps import Step, latex, latex_name, mathml

PAGE_URL = "/robots/custom?d="
LAB_URL = "/lab/robot/"
LAB_SHARED_URL = "/lab/robot/?d="


def esc(text: object) -> str:
    return html.escape(str(text), quote=True)


def alt_math(tex: str, text: str, display: str = "inline") -> str:
    """MathML with its plain-text reading as alttext (for screen readers and copying)."""
    markup = mathml(tex, display)
    return markup.replace("<math", f'<math alttext="{esc(text)}"', 1)


# In a script element the HTML parser acts on "</script", "<!--" and "<script" (which can hide the
# element's end); JSON may write these three characters as escapes that mean the same string.
SCRIPT_SAFE = str.maketrans({"<": "\\u003c", ">": "\\u003e", "&": "\\u0026"})


def _json_script(ident: str, data: object) -> str:
    """Data for the page's script, with no '<', '>' or '&' that the HTML parser could act on."""
    blob = json.dumps(data, separators=(",", ":")).translate(SCRIPT_SAFE)
    return f'<script type="application/json" id="{ident}">{blob}</script>'


def head(title: str, scripts: tuple[str, ...] = ("/static/page.js",)) -> str:
    tags = "".join(f'<script type="module" src="{src}" data-origin="{ORIGIN}"></script>' for src in scripts)
    return (
        '<!doctype html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{esc(title)}</title>"
        f"{head_links()}"
        '<link rel="stylesheet" href="/static/page.css">'
        '<link rel="stylesheet" href="/static/robots.css">'
        f"{tags}</head><body>"
    )


def footer() -> str:
    return (
        f'<footer><p>rplab {__version__} · <a href="/robots/">All robots</a> · '
        '<a href="/">The exam page</a> · <a href="/docs">JSON API</a> · every formula derived with sympy '
        "from the robot's Lagrangian.</p></footer></body></html>"
    )


def crumbs() -> str:
    return (
        '<nav class="crumbs" aria-label="Pages"><a href="/robots/">All robots</a> · '
        '<a href="/">The exam page (the RP robot, exercise by exercise)</a></nav>'
    )


# ---------------------------------------------------------------- the robot's page


def joint_kind(t: str) -> str:
    return "revolute" if t == "R" else "prismatic"


def dh_table(d: robots.Description) -> str:
    """The DH table, with each joint variable where it enters (theta for R, d for P)."""
    q, _, _ = joint_symbols(d.n)
    rows = []
    for i, j in enumerate(d.joints):
        theta = j.theta + q[i] if j.type == "R" else j.theta
        dist = j.d + q[i] if j.type == "P" else j.d
        cells = "".join(f"<td>{alt_math(latex(e), str(e))}</td>" for e in (j.alpha, j.a, dist, theta))
        rows.append(f"<tr><th scope='row'>{i + 1}</th><td>{j.type} ({joint_kind(j.type)})</td>{cells}</tr>")
    return (
        '<div class="table-box"><table class="dh"><caption>Denavit–Hartenberg table: '
        "A<sub>i</sub> = Rot<sub>z</sub>(θ<sub>i</sub>) Trans<sub>z</sub>(d<sub>i</sub>) "
        "Trans<sub>x</sub>(a<sub>i</sub>) Rot<sub>x</sub>(α<sub>i</sub>) [rad, m]</caption>"
        "<thead><tr><th scope='col'>i</th><th scope='col'>joint</th><th scope='col'>α<sub>i</sub></th>"
        "<th scope='col'>a<sub>i</sub></th><th scope='col'>d<sub>i</sub></th><th scope='col'>θ<sub>i</sub></th>"
        f"</tr></thead><tbody>{''.join(rows)}</tbody></table></div>"
    )


def _vector(values) -> str:
    tex = r"\left(" + ", ".join(latex(e) for e in values) + r"\right)"
    return alt_math(tex, "(" + ", ".join(str(e) for e in values) + ")")


def links_table(d: robots.Description) -> str:
    rows = []
    for i, link in enumerate(d.links):
        inertia = [(k, e) for k, e in zip(INERTIA_KEYS, link.inertia, strict=True) if e != 0]
        shown = ", ".join(f"{k}: {alt_math(latex(e), str(e))}" for k, e in inertia) or "0"
        rows.append(
            f"<tr><th scope='row'>{i + 1}</th><td>{alt_math(latex(link.mass), str(link.mass))}</td>"
            f"<td>{_vector(link.com)}</td><td>{shown}</td></tr>"
        )
    return (
        '<div class="table-box"><table class="links"><caption>Links: mass [kg], centre of mass in the '
        "link's frame [m], inertia about it in that frame [kg m²]</caption>"
        "<thead><tr><th scope='col'>link</th><th scope='col'>mass</th><th scope='col'>centre of mass</th>"
        f"<th scope='col'>inertia</th></tr></thead><tbody>{''.join(rows)}</tbody></table></div>"
    )


def coordinates_note(d: robots.Description) -> str:
    """What q1..qn are, for a robot in absolute link angles (nothing for the DH joint variables)."""
    if not d.absolute:
        return ""
    return (
        '<p class="coordinates" role="note">Absolute link angles: q1 … q'
        + str(d.n)
        + " [rad] are the links' "
        "angles, each the sum of the DH table's joint variables up to its joint (q_i = θ1 + … + θi, offsets "
        "aside); every formula below and every answer checked reads them so.</p>"
    )


def base_table(d: robots.Description) -> str:
    """Where frame 0 is in the world frame; nothing for a robot without a base."""
    if d.base is None:
        return ""
    rotation = alt_math(latex(d.base_rotation), str(d.base_rotation.tolist()))
    angles = f"<td>{_vector(d.base.angles)} [rad]</td>" if d.base.angles else "<td>given as a matrix</td>"
    return (
        '<div class="table-box"><table class="base"><caption>Base: frame 0 in the world frame, '
        "p<sub>world</sub> = R p<sub>0</sub> + t (positions, Jacobians and gravity are the world's)</caption>"
        "<thead><tr><th scope='col'>roll, pitch, yaw</th><th scope='col'>R</th><th scope='col'>t [m]</th>"
        f"</tr></thead><tbody><tr>{angles}<td>{rotation}</td><td>{_vector(d.base.translation)}</td></tr>"
        "</tbody></table></div>"
    )


def payloads_table(d: robots.Description) -> str:
    """The point masses the links carry; nothing for a robot without."""
    if not d.payloads:
        return ""
    rows = "".join(
        f"<tr><th scope='row'>{k}</th><td>{p.link + 1}</td><td>{alt_math(latex(p.mass), str(p.mass))}</td>"
        f"<td>{_vector(p.at)}</td></tr>"
        for k, p in enumerate(d.payloads, start=1)
    )
    return (
        '<div class="table-box"><table class="payloads"><caption>Payloads: point masses [kg] carried by a link, '
        "at a place in the link's frame [m], folded into the link (mass added, centre of mass and inertia "
        "moved)</caption><thead><tr><th scope='col'>payload</th><th scope='col'>link</th>"
        f"<th scope='col'>mass</th><th scope='col'>at</th></tr></thead><tbody>{rows}</tbody></table></div>"
    )


def friction_table(d: robots.Description) -> str:
    """Each joint's viscous and Coulomb friction, in its joint's units; nothing for a robot without."""
    if not d.friction:
        return ""
    rows = []
    for i, ((fv, fc), kind) in enumerate(zip(d.friction, d.joint_types, strict=True)):
        units = ("N m s/rad", "N m") if kind == "R" else ("N s/m", "N")
        rows.append(
            f"<tr><th scope='row'>{i + 1}</th><td>{alt_math(latex(fv), str(fv))} {units[0]}</td>"
            f"<td>{alt_math(latex(fc), str(fc))} {units[1]}</td></tr>"
        )
    return (
        '<div class="table-box"><table class="friction"><caption>Joint friction, '
        "τ<sub>f,i</sub> = F<sub>v,i</sub> q̇<sub>i</sub> + F<sub>c,i</sub> sign(q̇<sub>i</sub>): a torque at "
        "a revolute joint, a force at a prismatic one</caption>"
        "<thead><tr><th scope='col'>joint</th><th scope='col'>viscous F<sub>v</sub></th>"
        f"<th scope='col'>Coulomb F<sub>c</sub></th></tr></thead><tbody>{''.join(rows)}</tbody></table></div>"
    )


def parameters_table(d: robots.Description) -> str:
    rows = "".join(
        f"<tr><th scope='row'><span class='sr-only'>{esc(k)}</span>{alt_math(latex_name(k), k)}</th><td>{v:g}</td><td>{esc(d.units.get(k) or '—')}</td></tr>"
        for k, v in d.values.items()
    )
    return (
        '<div class="table-box"><table class="parameters"><caption>Parameter values (derivations keep '
        "the names; numbers, the figure and the lab use these values)</caption>"
        "<thead><tr><th scope='col'>name</th><th scope='col'>value</th><th scope='col'>unit</th></tr></thead>"
        f"<tbody>{rows}</tbody></table></div>"
    )


def formula(step: Step, ident: str) -> str:
    """One derivation step as a display formula, in the exam page's style."""
    markup = alt_math(step.latex, f"{step.title}: {step.text}", "block")
    # Every matrix gets its entry-by-entry form: the page's script shows it where the shape, as laid
    # out, is wider than the column (a width estimated from the text missed Ṁ − 2S at 1280 px).
    by_rows, by_entry = broken(step), entrywise(step, fits=0)
    if by_rows:  # a long sum or vector (c, g, T, τ): a few terms per row, as on the exam page
        markup = by_rows
    elif by_entry:  # a matrix wider than its column: its entries one per row (robot-page.js)
        markup = f'<div class="wide">{markup}</div><div class="narrow">{by_entry}</div>'
    return (
        f'<div class="formula" id="step-{esc(ident)}" data-step="{esc(step.key)}" '
        f'data-title="{esc(step.title)}">{markup}</div>'
    )


def derivation_section(m: RobotModel) -> str:
    """The model at a glance (M, c, g) and, on request, every step of its derivation."""
    glance = "".join(formula(m.steps[k], f"glance-{k}") for k in ("M", "c", "g"))
    steps = "".join(
        f'<div class="step"><h3 id="step-{esc(key)}-h">{esc(st.title)}</h3>{formula(st, key)}</div>'
        for key, st in m.steps.items()
    )
    return (
        '<section class="model" aria-labelledby="model-h"><h2 id="model-h">Dynamic model</h2>'
        "<p>τ = M(q) q̈ + c(q, q̇) + g(q), derived with sympy from the Lagrangian: kinetic energy by "
        "König's theorem from the DH frames, M the Hessian of T in the joint velocities, c from the "
        "Christoffel symbols, g the gradient of the potential energy.</p>"
        f"{glance}"
        '<details class="solution" id="derivation"><summary>Show the derivation</summary>'
        f'<div class="solution-body">{steps}</div></details></section>'
    )


def _coefficient(k: int, expr) -> str:
    """a_k = its combination of parameters; a long sum a few terms per row (4R's a1 scrolled at 1280 px)."""
    step = Step(f"a{k}", f"a{k}", f"a_{{{k}}}", expr)
    return broken(step) or alt_math(f"a_{{{k}}} = {latex(expr)}", f"a{k} = {expr}")


def parametrization_section(d: robots.Description, m: RobotModel) -> str:
    """a, Y, r, why r is minimal, and the parameter values that lower it."""
    par = m.parametrization
    names = ", ".join(d.dynamic_names) or "none"
    coefficients = "".join(
        f'<li><div class="coef" data-title="a{k + 1}">{_coefficient(k + 1, e)}</div></li>'
        for k, e in enumerate(par.coefficients)
    )
    if par.special_cases:
        rows = "".join(
            f"<tr><th scope='row'>{esc(case.name)} = {case.value:g}</th><td>{case.r}</td>"
            f"<td>{esc(case.meaning)}</td></tr>"
            for case in par.special_cases
        )
        special = (
            '<div class="table-box"><table><caption>Special cases: values that make fewer coefficients '
            "identifiable</caption><thead><tr><th scope='col'>case</th><th scope='col'>r then</th>"
            f"<th scope='col'>why</th></tr></thead><tbody>{rows}</tbody></table></div>"
        )
    else:
        special = "<p>No single parameter value lowers r for this robot.</p>"
    return (
        '<section class="parametrization" aria-labelledby="par-h">'
        '<h2 id="par-h">Minimal linear parametrization</h2>'
        f"<p>τ = Y(q, q̇, q̈) a with <strong>r = {par.r}</strong> dynamic coefficients, each a "
        f"combination of the dynamic parameters ({esc(names)}):</p>"
        f'<ol class="coefficients">{coefficients}</ol>'
        f"{formula(m.steps['Y'], 'par-Y')}"
        '<h3 id="why-minimal">Why r is minimal</h3>'
        "<p>Written over the state monomials (the joints' sines and cosines, the prismatic joints' "
        "q, and q̇, q̈), every component of τ has, on each monomial, a coefficient that is a linear "
        "form in products of the dynamic parameters. The coefficients a are a basis of the span of "
        f"those forms: its dimension is r = {par.r} (computed with the known lengths and g at generic "
        "values), so no set of fewer coefficients reproduces τ at every state, and every a<sub>k</sub> "
        "is one of the forms, so none is a combination of the others. Y a = τ is then checked exactly.</p>"
        f"{special}</section>"
    )


def check_section(d: robots.Description, m: RobotModel, robot_attr: str) -> str:
    """Answer boxes for M_ij (i <= j), c_i and g_i, checked by /api/check with this robot."""
    table = robot_quantities(m)
    names = [f"M{i}{j}" for i in range(1, m.n + 1) for j in range(i, m.n + 1)]
    names += [f"c{i}" for i in range(1, m.n + 1)] + [f"g{i}" for i in range(1, m.n + 1)]
    joint_names = [s.name for s in (*m.q, *m.dq)]
    uses = ", ".join([*joint_names, *d.values])
    forms = []
    for name in names:
        symbol, meaning, _ = table[name]
        ident = f"ans-{name}"
        forms.append(
            f'<form class="answer" {robot_attr} data-quantity="{name}" novalidate>'
            f'<label for="{ident}">{alt_math(symbol, name)} <span class="meaning">{esc(meaning)}</span></label>'
            f'<div class="answer-row"><input id="{ident}" name="answer" type="text" autocomplete="off" '
            f'autocapitalize="off" spellcheck="false" aria-describedby="{ident}-uses {ident}-fb">'
            f'<button type="submit">Check</button></div>'
            f'<p class="uses" id="{ident}-uses">may use: <code>{esc(uses)}</code></p>'
            f'<output id="{ident}-fb" class="feedback" aria-live="polite"></output></form>'
        )
    return (
        '<section class="check" aria-labelledby="check-h"><h2 id="check-h">Check your answer</h2>'
        '<p class="hint">Type an expression in plain text, for example <code>m2*dc2**2 + I2</code> or '
        "<code>cos(q2)</code>; the checker compares it with the derivation and tells you what differs.</p>"
        f'<div class="answers">{"".join(forms)}</div>'
        "<noscript><p>Checking answers needs JavaScript; the same checker answers "
        "<code>POST /api/check</code>.</p></noscript></section>"
    )


def _snippet(ident: str, language: str, code: str) -> str:
    return (
        f'<div class="snippet"><div class="snippet-head"><span>{language}</span>'
        f'<button type="button" class="copy" data-copy="{ident}" aria-label="Copy the {language} example">'
        f'Copy</button></div><pre><code id="{ident}" class="origin">{esc(code)}</code></pre></div>'
    )


def code_section(d: robots.Description, spec: object, symbolic: bool = True) -> str:
    model = Example(0, "", "/api/robots/model", {"robot": spec})
    zeros = [0.0] * d.n
    dynamics = Example(0, "", "/api/robots/dynamics", {"robot": spec, "q": zeros, "dq": zeros, "ddq": zeros})
    if not symbolic:
        return (
            '<section class="code" aria-labelledby="code-h"><h2 id="code-h">Use it from code</h2>'
            "<p><code>POST /api/robots/dynamics</code> returns M, c, g and τ at one state, by Newton–Euler "
            '(SI units; every route is listed at <a href="/docs">/docs</a>).</p>'
            f"{_snippet('code-curl', 'curl', dynamics.curl())}"
            f"{_snippet('code-python', 'Python', dynamics.python())}</section>"
        )
    return (
        '<section class="code" aria-labelledby="code-h"><h2 id="code-h">Use it from code</h2>'
        "<p><code>POST /api/robots/model</code> returns M, c, g, Y, a and every step above (LaTeX and "
        "plain text); <code>POST /api/robots/dynamics</code> their numbers at one state (SI units; every "
        'route is listed at <a href="/docs">/docs</a>).</p>'
        f"{_snippet('code-curl', 'curl', model.curl())}{_snippet('code-python', 'Python', model.python())}"
        f"{_snippet('code-dynamics', 'curl', dynamics.curl())}</section>"
    )


def share_section(token: str) -> str:
    url = ORIGIN + PAGE_URL + token
    return (
        '<section class="share" aria-labelledby="share-h"><h2 id="share-h">Share this robot</h2>'
        "<p>The link below holds the whole description (compressed), so it works on any rplab server, "
        "after restarts too.</p>"
        f"{_snippet('share-url', 'Link', url)}"
        f'<p><a id="download-json" href="/robots/custom/description.json?d={token}" download="robot.json">'
        "Download the description as JSON</a> (usable as <code>robot</code> in every API call)</p></section>"
    )


def lab_aside(url: str | None) -> str:
    if url is None:
        return (
            '<aside class="lab" aria-label="3D lab of this robot"><div class="lab-frame lab-missing">'
            '<p class="lab-idle" id="lab-placeholder">The 3D lab of any robot is not available on this '
            "server yet.</p></div></aside>"
        )
    return (
        '<aside class="lab live" aria-label="3D lab of this robot">'
        f'<div class="lab-frame"><iframe title="3D lab of this robot" src="{esc(url)}" loading="lazy" '
        'allow="fullscreen"></iframe></div>'
        f'<p class="lab-link"><a href="{esc(url)}" target="_blank" rel="noopener">Open the lab in its own '
        "tab</a></p></aside>"
    )


def robot_page(
    d: robots.Description, m: RobotModel | None, *, preset: str | None, token: str | None, lab: bool
) -> str:
    """A robot's page: table, figure, derivation, parametrization, answers, code, share and its lab.

    Without a model (m None: too large to derive symbolically) the page says so, and keeps the figure,
    the tables, the numeric route's call, the share link and the lab, which computes numerically.
    """
    if preset is not None:
        robot_attr, spec, data = f'data-robot="{esc(preset)}"', preset, ""
        lab_url = f"{LAB_URL}{preset}/"
        json_url = f"/robots/{preset}/description.json"
    else:
        robot_attr, spec = 'data-robot-json="robot-description"', d.source
        data = _json_script("robot-description", d.source)
        lab_url = LAB_SHARED_URL + str(token)
        json_url = f"/robots/custom/description.json?d={token}"
    about = d.source.get("description") or f"A robot described by its DH table ({d.n} joints)."
    exam = (
        '<p class="exam-link">This is the robot of the exam: <a href="/">read its five exercises</a>.</p>'
        if preset == robots.EXAM
        else ""
    )
    download = (
        ""
        if token
        else f'<p><a href="{json_url}" download="{esc(preset)}.json">Download the description as JSON</a></p>'
    )
    if m is not None:
        model = derivation_section(m) + parametrization_section(d, m) + check_section(d, m, robot_attr)
    else:
        model = numeric_section()
    return (
        head(f"{d.name}: {d.joint_types} robot · rplab", scripts=("/static/page.js", "/static/robot-page.js"))
        + '<a class="skip" href="#main">Skip to the robot</a>'
        + site_bar("/robots/")
        + f'<header class="site"><div class="site-inner">{crumbs()}'
        + f"<h1>{esc(d.name)} <span>{esc(d.joint_types)} · {d.n} joints · {esc(about)}</span></h1>"
        + f"{exam}</div></header>"
        + '<main id="main"><div class="layout"><div class="reading">'
        + '<section class="robot" aria-labelledby="robot-h"><h2 id="robot-h">The robot</h2>'
        + f'<figure class="robot-figure">{robot_figure(d, m, "robot-fig")}<figcaption>The {esc(d.joint_types)} '
        + "robot drawn from its own kinematics (frame origins, centres of mass, tool).</figcaption></figure>"
        + dh_table(d)
        + coordinates_note(d)
        + links_table(d)
        + base_table(d)
        + payloads_table(d)
        + friction_table(d)
        + f"<p>Gravity in frame 0: {_vector(d.gravity)} m/s²; tool point in frame {d.n}: {_vector(d.tool)} m.</p>"
        + parameters_table(d)
        + f"{download}</section>"
        + model
        + code_section(d, spec, symbolic=m is not None)
        + (share_section(token) if token else "")
        + "</div>"
        + lab_aside(lab_url if lab else None)
        + f"</div></main>{data}"
        + footer()
    )


def numeric_section() -> str:
    """What a robot too large to derive gets instead of its derivation."""
    return (
        '<section class="model" aria-labelledby="model-h"><h2 id="model-h">Dynamic model</h2>'
        '<p class="numeric-note" role="note">This robot is too large to derive symbolically on '
        "request (its derivation is estimated to take too long, or its DH angles are not multiples of "
        "π/2), so this page has no "
        "derivation, no answer boxes and no Y a: the symbolic linear parametrization needs a derivable "
        "robot. M(q), c(q, q̇), g(q) and τ are computed numerically by the recursive Newton–Euler "
        "algorithm, in the lab beside this text (move its joint sliders) and by "
        "<code>POST /api/robots/dynamics</code>; the lab's exercise types (momentum integral, "
        "optimal velocity, minimum time, equilibria, PD + gravity compensation) and their "
        "<code>/api/robots/…</code> routes work on these numbers too, h by quadrature only.</p></section>"
    )


def error_page(title: str, message: str) -> str:
    """A clear page for a bad robot link or an unknown preset."""
    return (
        head(f"{title} · rplab", scripts=())
        + site_bar("/robots/")
        + f'<header class="site"><div class="site-inner">{crumbs()}<h1>{esc(title)}</h1></div></header>'
        + f'<main id="main"><p class="error-message" role="alert">{esc(message)}</p>'
        + '<p><a href="/robots/">Back to all robots</a>, or describe the robot again there.</p></main>'
        + footer()
    )


# ---------------------------------------------------------------- the gallery


def gallery_card(name: str, d: robots.Description) -> str:
    """One preset: its figure (from its own kinematics), name, joints and one line."""
    about = d.source.get("description", "")
    exam = (
        ' <a class="exam-link" href="/">The exam page: its five exercises</a>' if name == robots.EXAM else ""
    )
    return (
        f'<li class="robot-card" id="card-{esc(name)}"><figure class="robot-figure">'
        f"{robot_figure(d, robots.model(d), f'fig-{name}')}</figure>"
        f'<h3><a href="/robots/{esc(name)}">{esc(name)}</a> <span class="joints">{esc(d.joint_types)}</span></h3>'
        f"<p>{esc(about)}.{exam}</p></li>"
    )


def editor_section() -> str:
    """The form that describes a new robot; static/robots-editor.js builds its rows and posts it."""
    presets = {name: robots.preset(name) for name in robots.PRESETS}
    return (
        '<section class="describe" aria-labelledby="describe-h"><h2 id="describe-h">Describe a new robot</h2>'
        "<p>Type its DH table (A<sub>i</sub> = Rot<sub>z</sub>(θ) Trans<sub>z</sub>(d) Trans<sub>x</sub>(a) "
        "Rot<sub>x</sub>(α); q<sub>i</sub> adds to θ for R, to d for P), each link's mass, centre of "
        "mass and inertia (in the link's frame), gravity, the tool and a value for every name. Cells take "
        "numbers or expressions such as <code>l1/2</code> or <code>pi/2</code>. The server checks every "
        "cell and says what is wrong next to it.</p>"
        '<form id="describe" novalidate>'
        '<div class="editor-top"><label for="start-from">Start from</label> '
        '<select id="start-from">'
        + "".join(
            f'<option value="{esc(n)}"{" selected" if n == "2R" else ""}>{esc(n)}</option>' for n in presets
        )
        + "</select> "
        '<button type="button" id="load-preset">Load</button></div>'
        '<div id="editor" aria-live="off"></div>'
        '<div class="editor-actions"><button type="submit" id="derive">Derive this robot</button>'
        '<output id="describe-status" class="feedback" aria-live="polite"></output></div>'
        "</form>"
        "<noscript><p>The editor needs JavaScript; <code>POST /api/robots/model</code> takes the same "
        "description as JSON.</p></noscript>"
        f"{_json_script('robot-presets', presets)}</section>"
    )


def gallery_page() -> str:
    """/robots/: every preset with its figure, joints and one line, and the editor of a new robot."""
    cards = "".join(gallery_card(name, robots.robot(name)) for name in robots.PRESETS)
    return (
        head("The course's robots · rplab", scripts=("/static/page.js", "/static/robots-editor.js"))
        + '<a class="skip" href="#main">Skip to the robots</a>'
        + site_bar("/robots/")
        + '<header class="site"><div class="site-inner">'
        + '<nav class="crumbs" aria-label="Pages"><a href="/">The exam page (the RP robot, exercise by exercise)</a></nav>'
        + "<h1>The course's robots <span>pick one to read its dynamic model step by step, check your "
        + "answers and move it in 3D, or describe your own</span></h1></div></header>"
        + '<main id="main"><section aria-labelledby="presets-h"><h2 id="presets-h">Presets</h2>'
        + f'<ul class="gallery">{cards}</ul></section>'
        + editor_section()
        + "</main>"
        + footer()
    )
