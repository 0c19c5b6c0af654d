"""Exported questions say how to type a time derivative (q̇1 is dq1), as the answers need it."""

import io
import zipfile

from app.variants.variant import variant


def asks_velocities(template: str, seed: int) -> list[str]:
    return sorted(
        {s.name for q in variant(template, seed).questions for s in q.variables if s.name.startswith("dq")}
    )


def test_moodle_question_text_says_how_to_type_joint_velocities(client):
    names = asks_velocities("ex1", 1)
    assert names  # c(q, q̇) is asked
    xml = client.get("/api/export/moodle?template=ex1&seeds=1&qtype=stack").text
    for n in names:
        assert f"q̇{n[2:]} as {n}" in xml


def test_prairielearn_question_says_how_to_type_joint_velocities(client):
    names = asks_velocities("ex1", 1)
    blob = client.get("/api/export/prairielearn?template=ex1&seeds=1").content
    with zipfile.ZipFile(io.BytesIO(blob)) as z:
        pages = [z.read(n).decode() for n in z.namelist() if n.endswith("question.html")]
    assert pages
    for page in pages:
        if "pl-symbolic-input" in page and "dq1" in page:
            assert "q̇1 as dq1" in page
    assert any(f"q̇{n[2:]} as {n}" in page for page in pages for n in names)


def test_the_variant_page_says_it_too(client):
    assert "q̇1 as dq1" in client.get("/variants/ex1/1").text
