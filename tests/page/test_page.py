"""The exam page at the HTML level: exercises, figures, solutions, math, placeholders, differences."""

import json
import re
import xml.etree.ElementTree as ET
from html.parser import HTMLParser

import numpy as np
import pytest
import sympy as sp

from app import ROOT, robots
from app.exercises import ex3, ex4, rp
from app.exercises.rp import DEFAULT_ROBOT
from app.figures import SCALE, figure1, figure2
from app.page import page_html
from app.page.examples import ORIGIN, examples
from app.page.mathdown import PLACEHOLDER, PlaceholderError, make_renderer
from app.page.placeholders import resolve
from app.printed import REMARKS, differences
from app.quantities import quantities
from app.robots.exercises.optimal_velocity import optimal_velocity_pseudoinverse
from app.services.lab_page import lab_version
from app.steps import latex, mathml
from tests import exam_symbols as s

MATH = re.compile(r"<math\b.*?</math>", re.S)


@pytest.fixture(scope="module")
def html() -> str:
    return page_html().decode("utf-8")


class Outline(HTMLParser):
    """Headings, ids, and the text a reader sees outside math, code and scripts."""

    HIDDEN = {"math", "code", "pre", "script", "style", "title", "desc"}

    def __init__(self):
        super().__init__()
        self.stack: list[str] = []
        self.headings: list[int] = []
        self.ids: set[str] = set()
        self.visible: list[str] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        if re.fullmatch(r"h[1-6]", tag):
            self.headings.append(int(tag[1]))
        if tag not in {"meta", "link", "input", "br", "img", "line", "circle", "path", "rect", "polyline"}:
            self.stack.append(tag)

    def handle_startendtag(self, tag, attrs):  # noqa: ARG002 - HTMLParser's handler signature
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])

    def handle_endtag(self, tag):
        if tag in self.stack:
            while self.stack and self.stack.pop() != tag:
                pass

    def handle_data(self, data):
        if not self.HIDDEN & set(self.stack):
            self.visible.append(data)


def outline(html: str) -> Outline:
    parser = Outline()
    parser.feed(html)
    return parser


def section(html: str, n: int) -> str:
    start = html.index(f'<section class="exercise" id="ex{n}"')
    end = html.find('<section class="exercise"', start + 1)
    return html[start : end if end > 0 else len(html)]


def test_every_exercise_has_statement_figure_solution_answers_code_and_lab(html):
    for n in range(1, 6):
        part = section(html, n)
        assert f'<h2 id="ex{n}-h">' in part
        assert '<div class="statement"><p>' in part
        svg = re.search(r"<svg class=\"figure.*?</svg>", part, re.S)
        assert svg, f"exercise {n} has no figure"
        assert re.search(r"<title id=\"[^\"]+\">Fig\. [12]", svg.group(0))
        assert re.search(r"<desc id=\"[^\"]+\">[^<]{80,}</desc>", svg.group(0)), (
            "figure without text alternative"
        )
        assert "<figcaption>" in part
        solution = re.search(r'<details class="solution" id="ex\d-solution">(.*?)</details>', part, re.S)
        assert solution and solution.group(1).count("<math") >= 3
        for q in quantities().values():
            if q.exercise == n:
                assert f'data-quantity="{q.name}"' in part and f'id="ans-{q.name}"' in part
        assert f'data-src="/lab/ex{n}/?v={lab_version(f"/lab/ex{n}/")}"' in part and 'loading="lazy"' in part
        assert f"{examples()[n].path}" in part and "curl -s -X POST" in part and "urllib.request" in part


def test_no_raw_tex_or_placeholder_is_visible(html):
    text = "".join(outline(html).visible)
    assert "Show the solution" in text and "Exercise 5" in text
    for raw in ("$", "\\frac", "\\dot", "\\left", "\\begin", "{{", "}}", "\\"):
        assert raw not in text, f"{raw!r} is visible as text"


def test_every_mathml_fragment_parses_and_holds_no_tex(html):
    fragments = MATH.findall(html)
    assert len(fragments) > 100
    for fragment in fragments:
        root = ET.fromstring(fragment)
        assert root.tag == "{http://www.w3.org/1998/Math/MathML}math"
        leftover = [t for t in root.itertext() if "\\" in t]
        assert not leftover, f"TeX left inside MathML: {leftover}"


def test_headings_in_order_and_ids_unique(html):
    parser = outline(html)
    assert parser.headings[0] == 1 and parser.headings.count(1) == 1
    for before, after in zip(parser.headings, parser.headings[1:], strict=False):
        assert after <= before + 1, f"heading jumps from h{before} to h{after}"
    ids = re.findall(r'\sid="([^"]+)"', html)
    assert len(ids) == len(set(ids)), "duplicate ids"


def test_every_placeholder_in_content_resolves():
    sources = sorted((ROOT / "content" / "exams" / "2024-09-19").glob("*.md"))
    found = [m.groups() for path in sources for m in PLACEHOLDER.finditer(path.read_text())]
    assert len(found) > 40
    for kind, key in found:
        assert resolve(kind, key, True)


@pytest.mark.parametrize(
    "source",
    ["{{math:model.nope}}", "{{diff:M11}}", "{{remark:nope}}", "{{nope:ex1}}", "see {{diff:Y12}} inline"],
)
def test_an_unresolved_placeholder_is_an_error(source):
    with pytest.raises(PlaceholderError):
        make_renderer(resolve)(source)


def exam_model() -> robots.RobotModel:
    """The engine's derivation of the exam's robot, whose steps the page shows."""
    return robots.model(rp.description())


def without_alttext(markup: str) -> str:
    return re.sub(r' alttext="[^"]*"', "", markup)


def test_results_come_from_the_solvers_not_from_typed_tex(html):
    # The displayed M(q) is the engine's derivation's own MathML, byte for byte (the page adds an alttext).
    plain = without_alttext(html)
    assert exam_model().steps["M"].mathml in plain
    assert ex4.derivation()["x_eq"].mathml in plain


def test_every_formula_has_a_plain_text_alttext(html):
    formulas = re.findall(r"<math [^>]*>", html)
    assert len(formulas) > 100
    missing = [f for f in formulas if not re.search(r'alttext="[^"]+"', f)]
    assert not missing, missing[:3]
    # A derived step's alttext is the checker's own syntax of its expression.
    assert f'alttext="M(q) = {exam_model().steps["M"].text}"' in html


def test_long_sums_are_broken_into_rows_and_keep_every_term(html):
    """Ex. 4's law in rows, and every term of each component is on one of its rows."""
    from app.page.breaking import _rows

    block = re.search(r'id="step-ex4-tau_law".*?</math>', html, re.S).group(0)
    assert 'mtable class="broken"' in block and block.count("<mtr>") >= 6
    assert "scroll sideways" not in html
    from app.page.breaking import _pieces, _terms

    for component in ex4.derivation()["tau_law"].expr:
        terms = _terms(component)
        assert sp.simplify(sp.Add(*terms) - component) == 0  # distributing a long term changes nothing
        rows = " ".join(_rows(component))
        for term in terms:
            # A term wider than a row continues on the next rows, a factor each: their product is it.
            pieces = _pieces(term)
            assert sp.simplify(sp.Mul(*pieces) - term) == 0
            for piece in pieces:
                assert latex(-piece if latex(piece).startswith("-") else piece) in rows


def test_every_printed_difference_is_shown_at_its_formula(html):
    for d in differences():
        part = section(html, d.exercise)
        note = re.search(rf'<aside class="printed-diff" id="diff-{d.quantity}".*?</aside>', part, re.S)
        assert note, f"difference {d.quantity} not shown in exercise {d.exercise}"
        symbol = quantities()[d.quantity].symbol
        shown = without_alttext(note.group(0))
        assert mathml(f"{symbol} = {latex(d.printed)}", "inline") in shown
        assert mathml(f"{symbol} = {latex(d.derived)}", "inline") in shown
        before = part[: note.start()]
        # Right after a formula (or after another note that follows one).
        assert re.search(r"</math>(</div>)+\s*(<aside class=\"printed-diff\".*?</aside>\s*)*$", before, re.S)
    for r in REMARKS:
        assert f'id="remark-{r.key}"' in section(html, r.exercise)


def test_figures_are_drawn_from_the_kinematics():
    q = (0.7, 0.3)
    svg = figure1(DEFAULT_ROBOT, q, ident="t1")
    x, y = rp.end_effector(DEFAULT_ROBOT, q)
    slider = re.search(r'<line class="slider" x1="[^"]+" y1="[^"]+" x2="([^"]+)" y2="([^"]+)"', svg)
    assert float(slider.group(1)) == pytest.approx(x * SCALE, abs=0.06)
    assert float(slider.group(2)) == pytest.approx(-y * SCALE, abs=0.06)
    task = ex4.Task(xE=0.55, yE=-0.25)
    wall = figure2(DEFAULT_ROBOT, task, ident="t2")
    tip = re.search(r'<circle class="tip" cx="([^"]+)" cy="([^"]+)"', wall)
    assert (float(tip.group(1)), float(tip.group(2))) == pytest.approx((0.55 * SCALE, 0.25 * SCALE), abs=0.06)


def test_page_and_assets_are_served_and_local(client, html):
    response = client.get("/")
    # Served with the address it was asked at in its code examples (the test client's).
    assert response.status_code == 200 and response.text == html.replace(ORIGIN, "http://testserver")
    for asset in ("page.css", "page.js", "labs.js", "answers.js", "fonts/DejaVuMathTeXGyre.ttf"):
        assert client.get(f"/static/{asset}").status_code == 200, asset
    texts = [html] + [
        (ROOT / "static" / f).read_text() for f in ("page.css", "page.js", "labs.js", "answers.js")
    ]
    for text in texts:
        for url in re.findall(r"(?:https?:)?//[A-Za-z0-9.-]+", text):
            assert url.endswith(("127.0.0.1", "www.w3.org")), f"reference to another host: {url}"


def test_code_examples_are_valid_calls(client):
    registered = set(client.get("/openapi.json").json()["paths"])
    for n, ex in examples().items():
        body = json.loads(re.search(r"-d '(.*)'", ex.curl()).group(1))
        assert body == ex.body
        compile(ex.python(), f"example{n}.py", "exec")
        # A route an example calls must exist: a missing one fails (it was a skip, counted as passing).
        assert ex.path in registered, f"the page's example calls {ex.path}, which the API does not serve"
        response = client.post(ex.path, json=ex.body)
        assert response.status_code == 200, (ex.path, response.text)


def test_appended_ex3_general_derivation_matches_the_numeric_pseudoinverse():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3))
    M = A @ A.T + 3 * np.eye(3)
    c = rng.uniform(0.5, 2.0, 2)
    steps = ex3.general_derivation()
    names = steps["generic_M"].expr
    values = {names[i, j]: M[i, j] for i in range(3) for j in range(3)}
    values.update({sp.Symbol("c_{1}"): c[0], sp.Symbol("c_{2}"): c[1]})
    symbolic = np.array(steps["generic"].expr.subs(values), dtype=float).reshape(3)
    assert symbolic == pytest.approx(optimal_velocity_pseudoinverse(M, 2, c), rel=1e-9)


def test_appended_ex4_law_structure_gives_the_control_torque():
    robot, gains, task = DEFAULT_ROBOT, ex4.Gains(), ex4.Task()
    q, dq, F = (0.3, 0.45), (0.2, -0.1), (-3.0, 0.5)
    x, y, dx, dy = ex4.end_effector_state(robot, q, dq)
    a = ex4.acceleration_command(gains, task, x, y, dx, dy)
    law = ex4.control_law_structure()["law"].expr
    numbers = {
        "M": rp.inertia(robot, q),
        "J": rp.jacobian(robot, q),
        r"\dot{J}": rp.jacobian_derivative(robot, q, dq),
        r"\dot{q}": np.array(dq).reshape(2, 1),
        "a": np.array(a).reshape(2, 1),
        "c": rp.coriolis(robot, q, dq).reshape(2, 1),
        "g": rp.gravity(robot, q).reshape(2, 1),
        "F": np.array(F).reshape(2, 1),
    }
    subs = {m: sp.Matrix(numbers[m.name]) for m in law.atoms(sp.MatrixSymbol)}
    tau = np.array(law.subs(subs).doit(), dtype=float).reshape(2)
    expected, _ = ex4.control_torque(robot, gains, task, q, dq, F)
    assert tau == pytest.approx(expected, rel=1e-9, abs=1e-9)
    assert s.q1 not in law.free_symbols


def test_notes_on_the_printed_solution_are_typeset_not_ascii(html):
    """Every difference and remark reads as MathML on the page, with no ASCII math left in it."""
    keys = [d.quantity for d in differences()] + [r.key for r in REMARKS]
    for key in keys:
        block = re.search(rf'id="(?:diff|remark)-{key}".*?</aside>', html, re.S).group(0)
        prose = re.sub(r"<math\b.*?</math>", "", block, flags=re.S)
        assert "<math" in block, key
        assert not re.search(r"\^|\bdq\d|\bddq\d|\bMa\b", prose), (key, prose)
