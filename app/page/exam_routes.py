"""Routes of the exam pages: /exams/ and /exams/<id>/, each exercise solved by the engine's type.

An exam folder is read off the event loop; each exercise's robot is derived in the workers (the
robot pages' cache), each numeric type solved as a typed-motion job under the solvers' CPU budget
(a lecturer's expression is parsed only in a worker process). A page is kept until a file of its
folder changes.
"""

import asyncio
import re
from pathlib import Path

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse, RedirectResponse

from app import robots
from app.exams import check, format, solve, types
from app.exams.format import Exam, ExamInvalid
from app.page import worked
from app.page.exam_pages import HOME_EXAM, Solved, error_page, exam_page, exams_index
from app.page.examples import served_from
from app.robots.derivation import Intractable
from app.robots.exercises import typed
from app.robots.exercises.budget import SOLVE_SECONDS
from app.robots.field_error import FieldError
from app.services import descriptions
from app.services.models import client_of, model_of
from app.workers import Busy, TimeLimit, within_budget

router = APIRouter(include_in_schema=False)
KILL_MARGIN = 5.0  # s beyond the solvers' own limit before a job's worker is killed
_kept: dict[str, tuple[tuple, str]] = {}  # exam id -> (its files' stamps, the page)


def _stamps(folder: Path) -> tuple:
    return tuple(sorted((p.name, p.stat().st_mtime_ns, p.stat().st_size) for p in folder.iterdir()))


async def _solved(ex: format.Exercise, request: Request) -> Solved:
    d = await descriptions.description(ex.robot)
    m = None
    try:
        await model_of(d, client_of(request), numeric=True)
        m = await asyncio.to_thread(robots.model, d)
    except Intractable:
        pass
    if not ex.solvable or not types.ENGINE[ex.type][2] or ex.type == "dynamic-model":
        return Solved(d, m, None)
    try:
        solution = await typed.pool().run(
            within_budget,
            solve.job,
            (ex.type, ex.parameters, ex.robot),
            SOLVE_SECONDS,
            None,
            time_limit=SOLVE_SECONDS + KILL_MARGIN,
        )
    except (FieldError, robots.DescriptionError, typed.Unsolvable, TimeLimit) as error:
        return Solved(d, m, None, refused=str(error))
    return Solved(d, m, solution)


@router.get("/exams/", response_class=HTMLResponse)
async def exams() -> HTMLResponse:
    """Every exam folder of content/exams/."""
    found, broken = [], {}
    for folder in check.folders():
        try:
            found.append(await asyncio.to_thread(format.read, folder))
        except ExamInvalid as error:
            broken[folder.name] = error.mistakes
    return HTMLResponse(exams_index(found, broken))


@router.get("/exams/{exam_id}")
def exam_without_slash(exam_id: str) -> RedirectResponse:
    return RedirectResponse(f"/exams/{exam_id}/" if re.fullmatch(format.ID_PATTERN, exam_id) else "/exams/")


@router.get("/exams/{exam_id}/", response_class=HTMLResponse)
async def exam(exam_id: str, request: Request) -> HTMLResponse:
    """One exam: statements, figures, solutions, answer boxes, labs and API calls."""
    if exam_id == HOME_EXAM:
        # one exam, one address: the home page is this exam's page
        return RedirectResponse("/")
    folder = check.CONTENT / exam_id
    if not re.fullmatch(format.ID_PATTERN, exam_id) or not (folder / format.EXAM_FILE).is_file():
        return HTMLResponse(
            error_page("No such exam", [f"There is no exam {exam_id[:40]!r} in content/exams/."]), 404
        )
    stamps = await asyncio.to_thread(_stamps, folder)
    kept = _kept.get(exam_id)
    if kept is not None and kept[0] == stamps:
        return HTMLResponse(served_from(kept[1].encode(), request))
    try:
        found: Exam = await asyncio.to_thread(format.read, folder)
        keys = await asyncio.to_thread(worked.mistakes, found)
        if keys:
            raise ExamInvalid(keys)
    except ExamInvalid as error:
        lines = [f"{exam_id}/{m}" for m in error.mistakes]
        return HTMLResponse(error_page("This exam folder has mistakes", lines), 422)
    try:
        # side by side: the typed-motion workers solve two at a time
        answers = await asyncio.gather(*(_solved(ex, request) for ex in found.exercises))
        solved = {ex.id: a for ex, a in zip(found.exercises, answers, strict=True)}
    except Busy as error:
        return HTMLResponse(
            error_page("Busy deriving other robots", [str(error)]),
            503,
            {"Retry-After": str(error.retry_after)},
        )
    page = await asyncio.to_thread(exam_page, found, solved)
    _kept[exam_id] = (stamps, page)
    return HTMLResponse(served_from(page.encode(), request))
