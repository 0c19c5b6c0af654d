"""A large Moodle export is streamed (memory does not grow with it) and split into whole quizzes, each
within an upload limit, that together hold exactly the questions of the one-file export."""

import subprocess
import sys
import tracemalloc
import xml.etree.ElementTree as ET

from app import ROOT
from app.variants import moodle, variant
from app.variants.export import MB, write_parts

TEMPLATES = ["ex4", "ex5"]  # STACK and Formulas categories both
SEEDS = range(300, 320)  # enough questions that the stream's fixed ~0.4 MB is far below the file


def warmed() -> None:
    """The families' derived models are built once per process: not what an export's size costs."""
    for template in TEMPLATES:
        for seed in SEEDS:
            variant(template, seed)


def peak_bytes(job) -> tuple[int, object]:
    """The most memory Python held while `job` ran, and what it returned."""
    tracemalloc.start()
    try:
        result = job()
        return tracemalloc.get_traced_memory()[1], result
    finally:
        tracemalloc.stop()


def questions(xml: bytes) -> list[tuple[str, str]]:
    """(category, question name) of every question, in order."""
    out, current = [], None
    for q in ET.fromstring(xml):
        if q.get("type") == "category":
            current = q.find("category/text").text
        else:
            out.append((current, q.find("name/text").text))
    return out


def test_the_streamed_export_holds_far_less_than_the_file_it_writes(tmp_path):
    warmed()
    held, whole = peak_bytes(lambda: moodle.quiz(TEMPLATES, SEEDS))  # the export as one bytes object
    streamed, _ = peak_bytes(
        lambda: write_parts(tmp_path / "q.xml", moodle.parts(TEMPLATES, SEEDS, moodle.QTYPES, 10**9))
    )
    print(
        f"{len(whole) / MB:.2f} MB of XML: one bytes object peaks at {held / MB:.2f} MB, streamed {streamed / MB:.2f} MB"
    )
    assert (tmp_path / "q.xml").read_bytes() == whole  # one part: the same bytes as before
    assert held > 1.5 * len(whole)  # the measure tells the two apart (2.1 x measured) ...
    assert streamed < len(whole) / 3  # ... and streaming never holds the file


def test_a_split_export_is_whole_quizzes_within_the_limit_with_every_question_once(tmp_path):
    whole = moodle.quiz(TEMPLATES, SEEDS)
    limit = len(whole) // 5
    files = write_parts(tmp_path / "q.xml", moodle.parts(TEMPLATES, SEEDS, moodle.QTYPES, limit))
    assert [f.name for f in files] == [f"q-{i:02d}.xml" for i in range(1, len(files) + 1)] and len(files) >= 5
    assert all(f.stat().st_size <= limit for f in files)
    split = [q for f in files for q in questions(f.read_bytes())]  # each part parses on its own
    assert split == questions(whole)  # the same questions, in the same categories, in the same order
    for f in files:  # every part opens with the category its first question belongs to
        assert ET.fromstring(f.read_bytes())[0].get("type") == "category"


def test_rplab_export_splits_at_max_file_mb(tmp_path):
    out = tmp_path / "quiz.xml"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "app",
            "export",
            "moodle",
            "--template",
            "ex4",
            "--seeds",
            "300-329",
            "--max-file-mb",
            "0.25",
            "-o",
            str(out),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    files = sorted(tmp_path.glob("quiz-*.xml"))
    assert len(files) >= 2 and not out.exists() and "files quiz-01.xml .. " in run.stdout, run.stdout
    assert all(f.stat().st_size <= 0.25 * MB for f in files)
    assert sum(len(questions(f.read_bytes())) for f in files) == len(
        questions(moodle.quiz(["ex4"], range(300, 330)))
    )
    refused = subprocess.run(
        [sys.executable, "-m", "app", "export", "moodle", "--max-file-mb", "0.05", "-o", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert refused.returncode == 2 and "at least 0.1" in refused.stderr
