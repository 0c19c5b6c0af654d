"""Routes of the robot workbench's pages: /robots/, /robots/<preset>, /robots/custom?d=<token>.

Pages are rendered off the event loop and kept (an LRU per preset or link); a bad link is a 422
page that names the field and the rule, a derivation queue that is full a 503 with Retry-After.
"""

import asyncio
from functools import cache

from fastapi import APIRouter, Query, Request
from fastapi.responses import HTMLResponse, JSONResponse

from app import robots
from app.errors import RequestError
from app.page.examples import served_from
from app.page.robot_pages import error_page, gallery_page, robot_page
from app.robots import share
from app.robots.derivation import Intractable
from app.services import descriptions
from app.services.models import client_of, model_of
from app.workers import Busy

router = APIRouter(include_in_schema=False)


@cache
def _gallery() -> str:
    return gallery_page()


_pages = descriptions.Remembered(32)  # (preset, token, symbolic) -> the page's bytes


def _page(preset: str | None, token: str | None, symbolic: bool) -> bytes:
    key = (preset, token, symbolic)
    found = _pages.get(key)
    if found is None:
        d = descriptions.preset(preset) if preset is not None else descriptions.remembered_token(token)
        m = robots.model(d) if symbolic else None  # None: too large to derive, a numeric page and lab
        found = robot_page(d, m, preset=preset, token=token, lab=True).encode()
        _pages.put(key, found)
    return found


async def _kept_page(preset: str | None, token: str | None, symbolic: bool = True) -> bytes:
    """A robot's page with its lab: kept, at once on the event loop (a thread's hop costs more than the
    answer under load); else rendered in a thread."""
    found = _pages.get((preset, token, symbolic))
    return found if found is not None else await asyncio.to_thread(_page, preset, token, symbolic)


def _error(status: int, title: str, message: str, headers: dict | None = None) -> HTMLResponse:
    return HTMLResponse(error_page(title, message), status_code=status, headers=headers)


async def _robot_response(d: robots.Description, request: Request, preset=None, token=None) -> HTMLResponse:
    try:
        await model_of(d, client_of(request), numeric=True)
    except Intractable:
        return HTMLResponse(served_from(await _kept_page(preset, token, False), request))
    except Busy as error:
        return _error(503, "Busy deriving other robots", str(error), {"Retry-After": str(error.retry_after)})
    except RequestError as error:  # e.g. a derivation stopped at its time limit
        return _error(422, "This robot could not be derived", error.msg)
    return HTMLResponse(served_from(await _kept_page(preset, token), request))


@router.get("/robots/", response_class=HTMLResponse)
async def gallery() -> HTMLResponse:
    """Every preset with its figure, and the editor of a new robot."""
    return HTMLResponse(await asyncio.to_thread(_gallery))


async def _shared(d: str) -> robots.Description | HTMLResponse:
    """The link's robot, read in a worker process (app.services.descriptions); a 422 page naming the field if none."""
    try:
        return await descriptions.shared(d)
    except robots.DescriptionError as error:
        return _error(422, "This robot link does not hold a robot", f"{error.field}: {error.rule}")
    except Busy as error:
        return _error(503, "Busy reading other robots", str(error), {"Retry-After": str(error.retry_after)})


@router.get("/robots/custom", response_class=HTMLResponse)
async def shared_robot(request: Request, d: str = Query(default="", max_length=share.MAX_TOKEN_CHARS + 1)):
    """The page of a robot described by its user, from its shareable link."""
    found = await _shared(d)
    if isinstance(found, HTMLResponse):
        return found
    return await _robot_response(found, request, token=share.encode(found))


@router.get("/robots/custom/description.json")
async def shared_robot_json(d: str = Query(default="", max_length=share.MAX_TOKEN_CHARS + 1)):
    """A shared robot's description, as a JSON file to download (usable as `robot` in the API)."""
    found = await _shared(d)
    if isinstance(found, HTMLResponse):
        return found
    return _download(found, "robot.json")


@router.get("/robots/{name}", response_class=HTMLResponse)
async def preset_robot(name: str, request: Request):
    """A preset's page, e.g. /robots/3R."""
    if name not in robots.PRESETS:
        return _error(
            404, "No such robot", f"There is no preset {name[:40]!r}; presets: {', '.join(robots.PRESETS)}."
        )
    # read in a thread the first time (Newton-Euler's M at sampled q: up to 100 ms, not on the loop)
    return await _robot_response(await descriptions.description(name), request, preset=name)


@router.get("/robots/{name}/description.json")
def preset_robot_json(name: str):
    """A preset's description as a JSON file."""
    if name not in robots.PRESETS:
        return JSONResponse({"detail": f"no preset {name[:40]!r}"}, status_code=404)
    return _download(descriptions.preset(name), f"{name}.json")


def _download(d: robots.Description, filename: str) -> JSONResponse:
    body = {k: v for k, v in d.source.items() if k != "fixed"}
    return JSONResponse(body, headers={"Content-Disposition": f'attachment; filename="{filename}"'})
