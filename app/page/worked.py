"""A worked exercise's optional keys in exam.toml (a solution written out with placeholders resolved from
the solvers, a drawn figure, answer boxes of the seed exam's checker, a documented example call, a lab
beside it): the mistakes of their values, by file, line and field.
"""

import tomllib

from app.exams import format
from app.exams.format import EXAM_FILE, Exam, Mistake
from app.figures import FIGURE_NAMES
from app.page.examples import examples
from app.page.mathdown import BLOCK_LINE, PLACEHOLDER, PlaceholderError, make_renderer
from app.page.placeholders import resolve
from app.quantities import quantities
from app.services.lab_page import LAB_TITLES

render = make_renderer(resolve)
# The labs a worked exercise may show beside it: one per exercise of the seed exam.
LABS = tuple(f"/lab/{name}/" for name in LAB_TITLES if name != "all")


def mistakes(exam: Exam) -> list[Mistake]:
    """What the optional keys name that rplab lacks, and every placeholder of its Markdown that does not
    resolve, each at its file, line and field."""
    text = (exam.folder / EXAM_FILE).read_text(encoding="utf-8")
    data = tomllib.loads(text)
    out = _placeholder_mistakes(exam.intro, data.get("intro"), "intro")
    for i, (ex, raw) in enumerate(zip(exam.exercises, data["exercise"], strict=True)):
        where = ("exercise", i)
        out += _placeholder_mistakes(ex.statement, raw["statement"], format._dotted((*where, "statement")))
        w = ex.worked
        if w is None:
            continue
        if w.solution is not None:
            out += _placeholder_mistakes(w.solution, raw["solution"], format._dotted((*where, "solution")))
        if w.figure is not None and w.figure not in FIGURE_NAMES:
            rule = f"unknown figure {w.figure!r}: {', '.join(FIGURE_NAMES)}"
            out.append(format._at(text, (*where, "figure"), rule))
        for name in w.answers:
            if name not in quantities():
                rule = f"unknown quantity {name!r}: {', '.join(quantities())}"
                out.append(format._at(text, (*where, "answers"), rule))
        routes = [e.path for e in examples().values()]
        if w.call is not None and w.call not in routes:
            rule = f"no example call of {w.call!r}: {', '.join(routes)}"
            out.append(format._at(text, (*where, "call"), rule))
        if w.lab is not None and w.lab not in LABS:
            out.append(format._at(text, (*where, "lab"), f"no lab {w.lab!r}: {', '.join(LABS)}"))
    return out


def _placeholder_mistakes(markdown: str | None, file: str | None, field: str) -> list[Mistake]:
    """Each placeholder of a Markdown file that names no step, difference or remark, at its line."""
    if markdown is None or file is None:
        return []
    out = []
    for number, line in enumerate(markdown.splitlines(), start=1):
        display = BLOCK_LINE.match(line.strip()) is not None
        for found in PLACEHOLDER.finditer(line):
            try:
                resolve(found.group(1), found.group(2), display)
            except PlaceholderError as error:
                out.append(Mistake(file, number, field, str(error)))
    if not out:
        try:
            render(markdown)
        except PlaceholderError as error:  # a placeholder where its kind may not stand (inline, display)
            out.append(Mistake(file, 1, field, str(error)))
    return out
