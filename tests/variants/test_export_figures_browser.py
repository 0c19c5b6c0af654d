"""The exported figures show in a real browser, for every template and robot family: each Moodle
question's image, its @@PLUGINFILE@@ file written beside the text as Moodle serves it, and each
PrairieLearn variant's clientFilesQuestion/ file as pl-figure shows it (an <img> of that file), decode
to a picture with the robot and its numbers drawn (dark pixels), not a broken-image box."""

import base64
import io
import re
import xml.etree.ElementTree as ET

import pytest
from PIL import Image

from app.variants.moodle import quiz
from app.variants.prairielearn import folders
from tests.typed_answers import SEEDS

INK = 0.004  # the share of dark pixels a drawn robot with a line of numbers has at least (a blank has 0)


@pytest.fixture
def page(browser):
    """One tab for every question's page: each is a navigation, not a new tab (seconds each)."""
    tab = browser.new_page(viewport={"width": 1280, "height": 900})
    yield tab
    tab.close()


def shown(page, page_file) -> list[tuple[int, float]]:
    """(natural width, share of dark pixels) of each image of the page, as Chromium draws it."""
    page.goto(page_file.as_uri())
    page.wait_for_function("[...document.images].every(i => i.complete)", timeout=20_000)
    out = []
    for img in page.query_selector_all("img"):
        width = img.evaluate("i => i.naturalWidth")
        picture = Image.open(io.BytesIO(img.screenshot())).convert("L")
        dark = sum(picture.histogram()[:128]) / (picture.width * picture.height)
        out.append((width, dark))
    return out


def test_every_moodle_questions_figure_shows(page, tmp_path):
    pages = 0
    for template, seeds in SEEDS.items():
        root = ET.fromstring(quiz([template], seeds))
        for q in root.findall("question"):
            text = q.find("questiontext")
            if text is None:
                continue  # a category
            folder = tmp_path / q.findtext("idnumber")
            folder.mkdir()
            for f in text.findall("file"):
                (folder / f.get("name")).write_bytes(base64.b64decode(f.text))
            html = text.findtext("text").replace("@@PLUGINFILE@@/", "")
            (folder / "question.html").write_text(f"<!doctype html><meta charset=utf-8><body>{html}")
            images = shown(page, folder / "question.html")
            assert images and all(w > 0 and dark > INK for w, dark in images), (folder.name, images)
            pages += 1
    assert pages > 30


def test_every_prairielearn_variants_figure_shows(page, tmp_path):
    pages = 0
    for template, seeds in SEEDS.items():
        for name, files in folders(template, seeds).items():
            for path, content in files.items():
                if not path.startswith("clientFilesQuestion/"):
                    continue
                folder = tmp_path / name
                (folder / "clientFilesQuestion").mkdir(parents=True, exist_ok=True)
                (folder / path).write_text(content)
                html = folder / (re.sub(r"\W", "_", path) + ".html")
                html.write_text(f'<!doctype html><meta charset=utf-8><body><img src="{path}" alt="">')
                images = shown(page, html)
                assert len(images) == 1 and images[0][0] > 0 and images[0][1] > INK, (name, path, images)
                pages += 1
    assert pages == sum(len(seeds) for seeds in SEEDS.values())
