"""The robot workbench's pages through the app (TestClient): gallery, a preset's page, shared links."""

import json
import re

import numpy as np
import pytest

from app import robots
from app.robots import share


def test_the_gallery_shows_every_preset_with_its_own_figure(client):
    page = client.get("/robots/").text
    for name in robots.PRESETS:
        card = re.search(rf'<li class="robot-card" id="card-{re.escape(name)}">(.*?)</li>', page, re.S)
        assert card, name
        assert '<svg class="figure fig-robot"' in card.group(1)
        assert f'href="/robots/{name}"' in card.group(1)
        assert robots.robot(name).joint_types in card.group(1)
    assert 'href="/"' in page and 'id="describe"' in page


def test_each_figure_is_drawn_from_the_robots_own_kinematics():
    # Different link lengths move the tool in the figure's description (numbers from the engine).
    from app.robot_figure import robot_figure

    short = robots.robot("2R")
    data = robots.preset("2R")
    data["parameters"]["l2"] = 0.8
    long = robots.robot(data)
    tool = robots.skeleton(long, [0.6, 0.5]).tool
    assert f"tool at ({tool[0]:.2f}, {tool[1]:.2f}" in robot_figure(long, robots.model(long), "f")
    assert robot_figure(short, robots.model(short), "f") != robot_figure(long, robots.model(long), "f")


def test_a_presets_page_shows_its_derivation_as_mathml_with_alttext(client):
    page = client.get("/robots/3R").text
    maths = re.findall(r"<math[^>]*>", page)
    assert len(maths) >= 20 and all("alttext=" in m for m in maths)
    m = robots.model(robots.robot("3R"))
    for key in m.steps:
        assert f'id="step-{key}"' in page
    assert f"r = {m.r}" in page and "Why r is minimal" in page
    for quantity in ("M11", "M13", "c2", "g3"):
        assert f'data-robot="3R" data-quantity="{quantity}"' in page
    assert "/api/robots/model" in page and "curl" in page


def test_a_shared_link_gives_the_page_and_the_download(client):
    data = robots.preset("PRP")
    data["name"] = "My PRP </script><b>"
    made = client.post("/api/robots/share", json={"robot": data})
    assert made.status_code == 200
    links = made.json()
    assert links["page"] == f"/robots/custom?d={links['d']}" and links["lab"] == f"/lab/robot/?d={links['d']}"
    page = client.get(links["page"])
    assert page.status_code == 200 and "My PRP &lt;/script&gt;&lt;b&gt;" in page.text
    assert "</script><b>" not in page.text  # the description's JSON cannot close its script element
    assert 'data-robot-json="robot-description"' in page.text and links["d"] in page.text
    download = client.get(links["download"])
    assert "attachment" in download.headers["content-disposition"]
    assert robots.robot(download.json()).key == share.decode(links["d"]).key


@pytest.mark.parametrize("name", ["<!--<script>", "a</script><!--", "x <script> & y > z"])
def test_no_robot_name_breaks_its_pages_embedded_json(client, name):
    """Inside <script> the HTML parser acts on "<!--", "<script" and "</script": none may appear."""
    data = robots.preset("PRP")
    data["name"] = name
    page = client.get(client.post("/api/robots/share", json={"robot": data}).json()["page"]).text
    blobs = dict(re.findall(r'<script type="application/json" id="([\w-]+)">(.*?)</script>', page, re.S))
    assert "robot-description" in blobs
    for blob in blobs.values():
        assert not {"<", ">", "&"} & set(blob), blob[:200]
    assert json.loads(blobs["robot-description"])["name"] == name
    assert page.count("<footer>") == 1


@pytest.mark.parametrize("token", ["", "abc", "!!", "A" * (share.MAX_TOKEN_CHARS + 1)])
def test_a_bad_link_is_a_clear_422_page(client, token):
    page = client.get("/robots/custom", params={"d": token})
    assert page.status_code == 422 and "does not hold a robot" in page.text
    assert client.get("/robots/custom/description.json", params={"d": token}).status_code == 422


def test_a_link_to_a_robot_that_is_not_one_names_the_field(client):
    data = robots.preset("2R")
    data["links"][1]["mass"] = -1
    token = share.encode(data)
    page = client.get("/robots/custom", params={"d": token})
    assert page.status_code == 422 and "links[1].mass: must be &gt; 0" in page.text


def test_unknown_preset_and_share_errors(client):
    assert client.get("/robots/nope").status_code == 404
    assert client.get("/robots/nope/description.json").status_code == 404
    data = robots.preset("2R")
    data["links"][1]["mass"] = -1
    refused = client.post("/api/robots/share", json={"robot": data})
    assert refused.status_code == 422 and refused.json()["detail"][0]["loc"] == [
        "body",
        "robot",
        "links",
        1,
        "mass",
    ]


def _spread(points: np.ndarray) -> float:
    """How far points are from lying on one line: the second singular value over the first."""
    s = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    return float(s[1] / s[0])


@pytest.mark.parametrize("name", list(robots.PRESETS))
def test_each_presets_figure_shows_its_arm_face_on_with_labels_clear(name):
    from app.robot_figure import robot_figure
    from tests.exam.test_figures import collisions, strokes

    d = robots.robot(name)
    svg = robot_figure(d, robots.model(d) if robots.derivable(d) else None, "f")
    assert collisions(svg) == []
    # The pose the figure states in words, and the links it draws (SVG px).
    q = [float(v) for v in re.findall(r"q\d = (-?[\d.]+) (?:rad|m)", svg)]
    drawn = np.array([p for kind, a, b, _ in strokes(svg) if kind in ("link", "slider") for p in (a, b)])
    skeleton = robots.skeleton(d, q)
    arm = np.vstack([skeleton.origins, skeleton.tool])
    # An arm that bends in space must not be drawn as one straight line (edge-on to the view).
    if _spread(arm) > 0.2:
        assert _spread(drawn) > 0.25 * _spread(arm), (name, q)
