"""The exam page at /: content/ rendered once at start-up with the math taken from the solvers."""

import contextlib
from collections.abc import AsyncIterator
from functools import cache

from fastapi import APIRouter, FastAPI
from fastapi.responses import FileResponse, HTMLResponse

from app import ROOT
from app.page.layout import page


@cache
def page_html() -> bytes:
    """The rendered page, built once per process (raises if a placeholder is unresolved)."""
    return page().encode("utf-8")


@contextlib.asynccontextmanager
async def _render_at_start_up(app: FastAPI) -> AsyncIterator[None]:
    # Runs inside the app's own lifespan, after warm_up(): the first visitor gets a cached page.
    page_html()
    yield


router = APIRouter(lifespan=_render_at_start_up)


@router.get("/", response_class=HTMLResponse, include_in_schema=False)
def index() -> HTMLResponse:
    """The five exercises with statements, figures, solutions, answer fields and labs."""
    return HTMLResponse(page_html())


@router.get("/favicon.ico", include_in_schema=False)
def favicon() -> FileResponse:
    """The icon browsers ask for by themselves (an SVG: every current browser takes it)."""
    return FileResponse(ROOT / "static" / "favicon.svg", media_type="image/svg+xml")
