"""The exam page at /: content/ rendered once per process, during the warm-up, with the solvers' math.

Also the site's small pages: /checker/ (what the answer checker accepts) and the favicon.
"""

import asyncio
import threading
from functools import cache

from fastapi import APIRouter, Request
from fastapi.responses import FileResponse, HTMLResponse

from app import ROOT
from app.page.checker_page import checker_page
from app.page.examples import served_from
from app.page.layout import page
from app.warmup import also_warm

_rendering = threading.Lock()  # a visitor during the warm-up's render waits for it, not renders again


def page_html() -> bytes:
    """The rendered page, built once per process (raises if a placeholder is unresolved)."""
    with _rendering:
        return _rendered()


@cache
def _rendered() -> bytes:
    return page().encode("utf-8")


also_warm(page_html)  # rendered after the derivations, so the first visitor usually finds it done
router = APIRouter()


@router.get("/", response_class=HTMLResponse, include_in_schema=False)
async def index(request: Request) -> HTMLResponse:
    """The five exercises with statements, figures, solutions, answer fields and labs."""
    # Rendered: answered on the event loop (a thread's hop costs more than the answer under load).
    page = _rendered() if _rendered.cache_info().currsize else await asyncio.to_thread(page_html)
    return HTMLResponse(served_from(page, request))


@router.get("/favicon.ico", include_in_schema=False)
def favicon() -> FileResponse:
    """The icon browsers ask for by themselves (an SVG: every current browser takes it)."""
    return FileResponse(ROOT / "static" / "favicon.svg", media_type="image/svg+xml")


@router.get("/checker/", response_class=HTMLResponse, include_in_schema=False)
def checker() -> HTMLResponse:
    """What the answer checker accepts, as a page (the same data as JSON at /api/check/grammar)."""
    return HTMLResponse(checker_page())
