"""An exam folder written in a test's temporary directory: exam.toml from text, statements beside it."""

import textwrap

import pytest

HEAD = """\
course = "Robotics 2"
date = 2025-01-15
title = "A small exam"
robot = "2R"
"""

MODEL = """
[[exercise]]
id = "1"
title = "Model"
statement = "ex1.md"
type = "dynamic-model"

[exercise.parameters]
asked = ["M11", "g2"]
"""


@pytest.fixture
def exam_folder(tmp_path):
    """write(toml_text, **files) -> the folder, with ex1.md .. ex3.md present unless given."""

    def write(toml: str, **files: str):
        folder = tmp_path / "exam"
        folder.mkdir(exist_ok=True)
        (folder / "exam.toml").write_text(textwrap.dedent(toml), encoding="utf-8")
        for k in (1, 2, 3):
            (folder / f"ex{k}.md").write_text(f"Exercise {k}: find $q_{k}$.", encoding="utf-8")
        for name, text in files.items():
            (folder / name.replace("_", ".")).write_text(text, encoding="utf-8")
        return folder

    return write
