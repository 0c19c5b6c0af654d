"""The exam page at /: the seed exam's folder through the exam pipeline, rendered once per process during
the warm-up, with the solvers' math.

Also the site's small pages: /checker/ (what the answer checker accepts) and the favicon.
"""

import asyncio
import contextlib
import threading
from functools import cache
from importlib.metadata import version

from fastapi import APIRouter, Request
from fastapi.responses import FileResponse, HTMLResponse

from app import ROOT
from app import cache as disk_cache
from app.exams import check, format
from app.exams.format import ExamInvalid
from app.page import worked
from app.page.checker_page import checker_page
from app.page.exam_pages import HOME_EXAM, engine_needed, error_page, home_page
from app.page.examples import served_from
from app.warmup import also_warm

_rendering = threading.Lock()  # a visitor during the warm-up's render waits for it, not renders again


def page() -> str:
    """The home page: the seed exam's content folder, every part of each exercise given by its keys
    (ExamInvalid names what in the folder stops it)."""
    exam = format.read(check.CONTENT / HOME_EXAM)
    found = worked.mistakes(exam)
    text = (exam.folder / format.EXAM_FILE).read_text(encoding="utf-8")
    for i, ex in enumerate(exam.exercises):
        # the home page solves nothing on a request: every part is the folder's
        if ex.worked is None or engine_needed(ex.worked):
            rule = "the home page's exercises give solution, figure, answers, call and lab"
            found.append(format._at(text, ("exercise", i), rule))
    if found:
        raise ExamInvalid(found)
    return home_page(exam, {})


def page_html() -> bytes:
    """The rendered page, built once per process (raises ExamInvalid if the folder has mistakes)."""
    with _rendering:
        return _rendered()


def _warm_page() -> None:
    """The warm-up's render: a folder with mistakes is the page's to say, not the warm-up's to fail."""
    with contextlib.suppress(ExamInvalid):
        page_html()


@cache
def _rendered() -> bytes:
    # From the disk cache when nothing that shapes the page changed: rendering it is about 4 s of CPU,
    # most of every start-up's warm-up.
    return disk_cache.cached(f"home-page-{page_fingerprint()}", lambda: page().encode("utf-8"))


def page_fingerprint() -> str:
    """Hash of what the home page is rendered from: the app's code, its static files (their hashes
    are in the page's links), the seed folder and the versions of the libraries that print the math."""
    code = [ROOT / "app", ROOT / "static", check.CONTENT / HOME_EXAM]
    return disk_cache.files_fingerprint(
        code, "*", *(version(d) for d in ("sympy", "latex2mathml", "markdown-it-py"))
    )


also_warm(_warm_page)  # rendered after the derivations, so the first visitor usually finds it done
router = APIRouter()


@router.get("/", response_class=HTMLResponse, include_in_schema=False)
async def index(request: Request) -> HTMLResponse:
    """The five exercises with statements, figures, solutions, answer fields and labs."""
    # Rendered: answered on the event loop (a thread's hop costs more than the answer under load).
    try:
        page = _rendered() if _rendered.cache_info().currsize else await asyncio.to_thread(page_html)
    except ExamInvalid as error:
        lines = [f"{HOME_EXAM}/{m}" for m in error.mistakes]
        return HTMLResponse(error_page("This exam folder has mistakes", lines), 422)
    return HTMLResponse(served_from(page, request))


@router.get("/favicon.ico", include_in_schema=False)
def favicon() -> FileResponse:
    """The icon browsers ask for by themselves (an SVG: every current browser takes it)."""
    return FileResponse(ROOT / "static" / "favicon.svg", media_type="image/svg+xml")


@router.get("/checker/", response_class=HTMLResponse, include_in_schema=False)
def checker() -> HTMLResponse:
    """What the answer checker accepts, as a page (the same data as JSON at /api/check/grammar)."""
    return HTMLResponse(checker_page())
