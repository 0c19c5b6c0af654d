"""The exam pages over the app: /exams/ lists the content's exams, each renders, its numbers are the
engine's routes' answers to the page's own copyable calls, its answer boxes are judged by the checker,
and a type rplab lacks says what it needs. The home page's exam (at /) is rendered by its keys; here
a copy of its folder without them stands in, every part by the engine's types."""

import html
import json
import re
import shutil

import pytest

from app import robots
from app.exams import check, format, types
from app.exams.check import CONTENT, folders
from app.page.exam_pages import HOME_EXAM

# The home page's exam with none of the keys that give its parts: the engine renders each of them.
ENGINE_SEED = f"{HOME_EXAM}-engine"
WORKED_KEYS = re.compile(r"^(solution|figure|answers|call|lab|intro|subtitle) = .*\n", re.M)
EXAMS = [f.name for f in folders(CONTENT) if f.name != HOME_EXAM] + [ENGINE_SEED]


@pytest.fixture(scope="module", autouse=True)
def content(tmp_path_factory):
    """The content's exams and the engine's copy of the home page's, as the app's exam folders."""
    root = tmp_path_factory.mktemp("exams")
    for folder in folders(CONTENT):
        (root / folder.name).symlink_to(folder)
    copy = root / ENGINE_SEED
    shutil.copytree(CONTENT / HOME_EXAM, copy)
    toml = copy / "exam.toml"
    toml.write_text(WORKED_KEYS.sub("", toml.read_text(encoding="utf-8")), encoding="utf-8")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(check, "CONTENT", root)
        yield root


def read(exam_id: str) -> format.Exam:
    return format.read(check.CONTENT / exam_id)


def page(client, exam_id: str) -> str:
    response = client.get(f"/exams/{exam_id}/")
    assert response.status_code == 200, response.text[:500]
    return response.text


def section(text: str, ex_id: str) -> str:
    found = re.search(rf'<section class="exam-exercise" id="ex-{re.escape(ex_id)}".*?</section>', text, re.S)
    assert found, ex_id
    return found.group(0)


def copyable_call(block: str) -> tuple[str, dict]:
    """The route and JSON body of the section's curl snippet, as a reader would copy them."""
    code = html.unescape(
        re.search(r'<code id="[^"]*-curl" class="origin">(.*?)</code>', block, re.S).group(1)
    )
    route = re.search(r"POST https?://[^/\s]+(/\S+)", code).group(1)
    body = json.loads(re.search(r"-d '(.*)'", code, re.S).group(1))
    return route, body


def shown_numbers(block: str) -> list[float]:
    return [float(v) for v in re.findall(r'<span class="number" data-value="([^"]+)"', block)]


def test_the_index_lists_every_exam_of_the_content(client):
    text = client.get("/exams/").text
    assert len(EXAMS) >= 3
    for name in [*EXAMS, HOME_EXAM]:
        exam = read(name)
        assert f'href="/exams/{name}/"' in text and html.escape(exam.title) in text


def test_the_home_pages_exam_is_the_home_page(client):
    response = client.get(f"/exams/{HOME_EXAM}/", follow_redirects=False)
    assert response.status_code == 307 and response.headers["location"] == "/"
    assert not WORKED_KEYS.search((check.CONTENT / ENGINE_SEED / "exam.toml").read_text(encoding="utf-8"))


@pytest.mark.parametrize("exam_id", EXAMS)
def test_every_exam_renders_its_metadata_and_every_exercise(client, exam_id):
    exam = read(exam_id)
    text = page(client, exam_id)
    assert html.escape(exam.title) in text and exam.date.isoformat() in text and exam.course in text
    for ex in exam.exercises:
        block = section(text, ex.id)
        assert html.escape(ex.title) in block
        if ex.solvable:
            assert ("<svg" in block or 'class="same-robot"' in block) and "Show the solution" in block
            assert "Open this robot's 3D lab" in html.unescape(block)
            assert copyable_call(block)[0] == types.ENGINE[ex.type][1]
        else:
            assert "<svg" in block or 'class="same-robot"' in block
            assert "Not yet solvable by rplab" in block and f"<code>{ex.type}</code>" in block


def _numeric_exercises():
    for name in EXAMS:
        # at collection, before the copy: its exercises are the home page's exam's
        for ex in format.read(CONTENT / (HOME_EXAM if name == ENGINE_SEED else name)).exercises:
            if ex.type in ("momentum-integral", "optimal-velocity", "min-time", "equilibria"):
                yield pytest.param(name, ex.id, ex.type, id=f"{name}-{ex.id}")


# Per type, the route's answer the page shows: in the order of its table's numbers.
def _route_numbers(kind: str, answer: dict) -> list[float]:
    if kind == "momentum-integral":
        return answer["h"]
    if kind == "optimal-velocity":
        return [*answer["dq_star"], *answer["momentum"], answer["kinetic_energy"]]
    if kind == "min-time":
        hits = [v for s in answer["saturating"] for v in (s["t"], s["tau"])]
        return [answer["T_star"], *hits]
    return [*(v for q in answer["equilibria"] for v in q), *answer["g"]]


@pytest.mark.parametrize(("exam_id", "ex_id", "kind"), list(_numeric_exercises()))
def test_a_solved_exercise_shows_the_routes_numbers_for_its_own_call(client, exam_id, ex_id, kind):
    block = section(page(client, exam_id), ex_id)
    route, body = copyable_call(block)
    answer = client.post(route, json=body)
    assert answer.status_code == 200, answer.text
    assert shown_numbers(block) == pytest.approx(_route_numbers(kind, answer.json()), rel=1e-9, abs=1e-12)


def test_the_seed_exam_points_at_the_general_types_with_its_preset():
    exam = format.read(CONTENT / "2024-09-19")
    assert exam.robot == robots.EXAM
    assert [ex.type for ex in exam.exercises] == [
        "dynamic-model",
        "momentum-integral",
        "optimal-velocity",
        "contact-force-control",
        "min-time",
    ]


@pytest.mark.parametrize("exam_id", EXAMS)
def test_a_redundancy_exercise_gives_a_call_its_route_answers(client, exam_id):
    text = page(client, exam_id)
    for ex in read(exam_id).exercises:
        if ex.type == "redundancy":
            route, body = copyable_call(section(text, ex.id))
            answer = client.post(route, json=body)
            assert answer.status_code == 200, answer.text
            assert answer.json().get("dq") or answer.json().get("ddq")


def test_answer_boxes_of_a_dynamic_model_are_judged_by_the_robot_checker(client):
    exam = read("2024-07-08")
    ex = next(e for e in exam.exercises if e.type == "dynamic-model")
    block = section(page(client, "2024-07-08"), ex.id)
    asked = re.findall(r'<form class="answer" data-robot="([^"]+)" data-quantity="([^"]+)"', block)
    assert [q for _, q in asked] == ex.parameters.asked and {r for r, _ in asked} == {ex.robot}
    m = robots.model(robots.robot(ex.robot))
    right = client.post("/api/check", json={"robot": ex.robot, "quantity": "M11", "answer": str(m.M[0, 0])})
    wrong = client.post("/api/check", json={"robot": ex.robot, "quantity": "M11", "answer": "m1"})
    assert right.json()["correct"] is True and wrong.json()["correct"] is False


def test_a_described_robots_boxes_carry_its_description(client):
    exam = read("2024-06-12")
    ex = next(e for e in exam.exercises if e.type == "dynamic-model")
    block = section(page(client, "2024-06-12"), ex.id)
    ident = re.search(r'data-robot-json="([^"]+)"', block).group(1)
    data = json.loads(
        re.search(rf'<script type="application/json" id="{ident}">(.*?)</script>', block).group(1)
    )
    m = robots.model(robots.robot(data))
    verdict = client.post("/api/check", json={"robot": data, "quantity": "M33", "answer": str(m.M[2, 2])})
    assert verdict.json()["correct"] is True


def test_numbers_on_the_page_carry_units(client):
    for exam_id in EXAMS:
        for value_and_unit in re.findall(r'data-value="[^"]+">[^<]+</span> ([^,<]*)', page(client, exam_id)):
            assert value_and_unit.strip(), exam_id


def test_an_unknown_exam_is_a_404_page(client):
    response = client.get("/exams/no-such-exam/")
    assert response.status_code == 404 and "No such exam" in response.text
    assert client.get("/exams/../../etc/").status_code == 404


def test_a_folder_with_mistakes_is_a_422_page_naming_them_and_listed_apart(client, tmp_path, monkeypatch):
    for name in EXAMS:  # the real exams beside a broken one
        (tmp_path / name).symlink_to(check.CONTENT / name)
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "exam.toml").write_text(
        'course = "Robotics 2"\ndate = 2025-01-15\nrobot = "2R"\n', encoding="utf-8"
    )
    monkeypatch.setattr(check, "CONTENT", tmp_path)
    response = client.get("/exams/broken/")
    assert response.status_code == 422
    assert "broken/exam.toml:1: title: a value is missing" in response.text
    index = client.get("/exams/").text
    assert "Folders with mistakes" in index and "<code>broken</code>" in index
    assert all(f'href="/exams/{name}/"' in index for name in EXAMS)


def test_the_seed_ex4_is_solved_and_its_call_is_answered_with_the_pages_rest_point_and_force(client):
    block = section(page(client, ENGINE_SEED), "4")
    assert "Not yet solvable" not in block and 'id="step-ex-4-J"' in block  # J(q) of the robot's derivation
    # the rest point x̄ = x_E + F_d/K_d [m] and the wall's force K_e F_d/K_d [N], each row with its unit
    text = re.sub(r"<[^>]+>", "", html.unescape(block))
    assert "x̄ = F_d/K_d + x_E" in text and "0.61 m" in text and "= F_d K_e/K_d" in text and "20 N" in text
    route, body = copyable_call(block)
    assert route == "/api/robots/interaction/simulate"
    answer = client.post(route, json=body)
    assert answer.status_code == 200, answer.text
    out, shown = answer.json(), shown_numbers(block)
    ss = out["steady_state"]
    # the table's order: x̄ (2), x(T) (2), q(T) (2), depth, the target's force, the wall's force, ...
    assert shown[:2] == pytest.approx(ss["x"], rel=1e-12)
    assert shown[6] == pytest.approx(ss["penetration"], rel=1e-12)
    assert shown[8] == pytest.approx(ss["normal_force"], rel=1e-12)
    assert shown[2:6] == pytest.approx([*out["x"][-1], *out["q"][-1]], abs=1e-6)
