"""The home page, /, is the seed exam's content folder through the exam pipeline: what the folder says
is what / shows, and the keys that give its parts give them to any other exam's page too."""

import re
import shutil

import pytest

from app import page as home
from app.exams import check
from app.page.exam_pages import HOME_EXAM


def section(text: str, ident: str) -> str:
    """An exercise's section, to the next exercise's or the end of the exercises."""
    start = text.index(f'<section class="exercise" id="{ident}"')
    return text[start : re.compile(r'<section class="ex|</main>').search(text, start + 1).start()]


@pytest.fixture
def exams(tmp_path, monkeypatch):
    """A copy of the content's exam folders, which the app then reads; the home page rendered anew."""
    root = tmp_path / "exams"
    shutil.copytree(check.CONTENT, root)
    monkeypatch.setattr(check, "CONTENT", root)
    home._rendered.cache_clear()
    yield root
    home._rendered.cache_clear()  # the next test's / is the real folder's again


def test_what_the_seed_folder_says_is_what_the_home_page_shows(client, exams):
    folder = exams / HOME_EXAM
    statement = folder / "ex3.md"
    statement.write_text(statement.read_text() + "\nA sentence only this copy holds.\n")
    toml = folder / "exam.toml"
    toml.write_text(toml.read_text().replace('short = "Optimal velocity"', 'short = "Best velocity"'))
    (folder / "intro.md").write_text("An introduction only this copy holds.\n")
    text = client.get("/").text
    block = section(text, "ex3")
    assert "A sentence only this copy holds." in block
    assert '<a href="#ex3"><span class="navno">3</span> <span class="navname">Best velocity</span>' in text
    assert '<div class="intro"><p>An introduction only this copy holds.</p>' in text
    assert "Optimal velocity" not in text


def test_a_mistake_in_the_seed_folder_is_named_not_rendered(client, exams):
    toml = exams / HOME_EXAM / "exam.toml"
    toml.write_text(toml.read_text().replace('lab = "/lab/ex2/"', 'lab = "/lab/ex9/"'))
    response = client.get("/")
    assert response.status_code == 422
    assert re.search(
        rf"{HOME_EXAM}/exam.toml:\d+: exercise\[2\].lab: no lab &#x27;/lab/ex9/&#x27;", response.text
    )
    toml.write_text(toml.read_text().replace('call = "/api/ex2/momentum-integral"\n', ""))
    with pytest.raises(check.ExamInvalid, match=r"exercise\[2\]: the home page's exercises give solution"):
        home.page()


def test_another_exam_takes_the_same_keys_beside_its_engine_parts(client, exams):
    toml = exams / "2024-07-08" / "exam.toml"
    keys = 'statement = "ex1.md"\nfigure = "fig2"\ncall = "/api/ex4/control-torque"\nlab = "/lab/ex4/"\n'
    toml.write_text(toml.read_text().replace('statement = "ex1.md"\n', keys, 1))
    text = client.get("/exams/2024-07-08/").text
    block = section(text, "ex1")
    assert '<svg class="figure' in block and "Figure 2: the RP robot in contact" in block
    assert "POST /api/ex4/control-torque" in block and 'id="ex1-python"' in block
    assert 'data-src="/lab/ex4/?v=' in block
    # the parts without a key are still the engine's: its M(q) and its robot checker's boxes
    assert 'id="step-ex1-M"' in block and 'data-robot="PRR" data-quantity="M11"' in block
    assert '<section class="exam-exercise" id="ex-2"' in text  # the other exercises as they were


def test_the_page_kept_on_disk_is_the_page_rendered_afresh(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    home._rendered.cache_clear()
    try:
        stored = home.page_html()  # rendered, then kept on disk
        assert [p.name.startswith("home-page-") for p in (tmp_path / "rplab").iterdir()] == [True]
        home._rendered.cache_clear()
        loaded = home.page_html()
    finally:
        home._rendered.cache_clear()
    assert loaded == stored == home.page().encode("utf-8")
