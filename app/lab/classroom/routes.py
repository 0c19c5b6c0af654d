"""Classroom mode's pages and sockets, all under /classroom/ on the app's own port.

* ``/classroom/``: the students' page, a follow / explore switch around one frame;
* ``/classroom/follow/`` (+ socket): the shared session, fed by the hub; nothing a follower sends
  reaches any Viser server;
* ``/classroom/explore/`` (+ socket): the student's own lab, seeded with the shared session's values;
* ``/classroom/presenter/<secret>/``: sets the secret as an HttpOnly, SameSite=Strict cookie and
  redirects to ``/classroom/presenter/``, so the projected address bar never shows the secret;
* ``/classroom/presenter/`` (+ ``lab/`` and its socket): the presenter's page and lab, for the
  cookie; ``/classroom/presenter/<secret>/lab/`` and its socket stay open to scripts.
  A wrong or missing secret gets a 403, page (saying what to do) or socket alike (uvicorn answers a socket closed
  before its handshake with 403). uvicorn runs without access logs, so the secret is never logged.
"""

from fastapi import APIRouter, Request, WebSocket
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse, Response

from app.lab.classroom.pages import (
    how_to_page,
    presenter_page,
    presenter_refused_page,
    room_full_page,
    students_page,
)
from app.lab.proxy import (
    Intake,
    client_address,
    gate,
    message_rate,
    receive_paced,
    refuse_full,
    relay,
    viser_page,
)
from app.services import access

router = APIRouter(include_in_schema=False)

NOT_CLASSROOM = "Classroom mode is off: start the server with `rplab serve --classroom`."
PRIVATE = {"Cache-Control": "no-store", "Referrer-Policy": "no-referrer"}
COOKIE = "rplab_presenter"
COOKIE_PATH = "/classroom/presenter"


def _classroom(app):
    return getattr(app.state, "classroom", None)


def _cookie_admits(classroom, cookies) -> bool:
    return classroom is not None and access.is_presenter(cookies.get(COOKIE), classroom.secret)


def _off() -> Response:
    return Response(NOT_CLASSROOM, status_code=404, media_type="text/plain")


def _forbidden() -> Response:
    # A page that says what to do (and hints at no secret): a lecturer who opened the presenter's
    # address in another browser, or a student who typed it, otherwise saw the browser's bare error.
    return HTMLResponse(presenter_refused_page(), status_code=403, headers=PRIVATE)


def _base_url(request: Request) -> str:
    settings = request.app.state.settings
    return settings.public_url or str(request.base_url).rstrip("/")


# -- students ------------------------------------------------------------------------------------


@router.get("/classroom/how-to/")
def how_to(request: Request) -> Response:
    """How a lecturer starts a classroom and the room joins it (whether or not one runs here)."""
    running = _classroom(request.app) is not None
    return HTMLResponse(how_to_page(access.students_url(_base_url(request)) if running else None))


@router.get("/classroom/")
def students(request: Request) -> Response:
    """The students' page: follow the presenter, or explore from the presenter's values."""
    if _classroom(request.app) is None:
        return _off()
    g = gate(request.app)
    if g.count >= g.limit:
        return HTMLResponse(room_full_page(g.limit), status_code=503)
    return HTMLResponse(students_page())


@router.get("/classroom/follow/")
def follow_page(request: Request) -> Response:
    if _classroom(request.app) is None:
        return _off()
    return viser_page(request)


@router.get("/classroom/explore/")
def explore_page(request: Request) -> Response:
    if _classroom(request.app) is None:
        return _off()
    return viser_page(request)


@router.get("/classroom/status")
def status(request: Request) -> Response:
    """How many follow and explore, and the cap (no secret, nothing about the presenter's address)."""
    classroom = _classroom(request.app)
    if classroom is None:
        return _off()
    g = gate(request.app)
    return JSONResponse(
        {
            **classroom.counts(),
            "connections": g.count,
            "max_connections": g.limit,
            "refused_bus_messages": classroom.bus.dropped,  # this worker's: unsigned, forged or replayed
        }
    )


@router.websocket("/classroom/follow")
async def follow_socket(ws: WebSocket) -> None:
    classroom = _classroom(ws.app)
    if classroom is None:
        await ws.close(code=1008)
        return
    g, address = gate(ws.app), client_address(ws)
    if not g.enter(address):
        await refuse_full(ws, address)
        return
    try:
        await classroom.hub.serve(ws, receive_paced, Intake(message_rate(ws.app)))
    finally:
        g.leave(address)


@router.websocket("/classroom/explore")
async def explore_socket(ws: WebSocket) -> None:
    classroom = _classroom(ws.app)
    if classroom is None:
        await ws.close(code=1008)
        return
    await relay(ws, classroom.lab.port("explore"))


# -- the presenter -------------------------------------------------------------------------------


@router.get("/classroom/presenter/")
def presenter(request: Request) -> Response:
    """The presenter's page (for the cookie): the students' URL and QR code above the presenter's lab."""
    classroom = _classroom(request.app)
    if not _cookie_admits(classroom, request.cookies):
        return _forbidden()
    url = access.students_url(_base_url(request))
    return HTMLResponse(presenter_page(url, access.qr_svg(url)), headers=PRIVATE)


@router.get("/classroom/presenter/lab/")
def presenter_lab_by_cookie(request: Request) -> Response:
    if not _cookie_admits(_classroom(request.app), request.cookies):
        return _forbidden()
    response = viser_page(request)
    response.headers.update(PRIVATE)
    return response


@router.websocket("/classroom/presenter/lab")
async def presenter_socket_by_cookie(ws: WebSocket) -> None:
    classroom = _classroom(ws.app)
    if not _cookie_admits(classroom, ws.cookies):
        await ws.close()  # before the handshake: uvicorn answers 403
        return
    await relay(ws, classroom.lab.port("present"), gated=False)  # the presenter always gets in


@router.get("/classroom/presenter/{secret}/")
def presenter_login(secret: str, request: Request) -> Response:
    """The printed presenter's URL: trade the secret for a cookie, then show an address without it."""
    classroom = _classroom(request.app)
    if classroom is None or not access.is_presenter(secret, classroom.secret):
        return _forbidden()
    response = RedirectResponse("/classroom/presenter/", status_code=303, headers=PRIVATE)
    response.set_cookie(
        COOKIE,
        secret,
        path=COOKIE_PATH,
        httponly=True,  # no script of any page reads it
        samesite="strict",  # no other site's page sends it
        secure=request.url.scheme == "https",  # behind a TLS proxy too (X-Forwarded-Proto)
    )
    return response


@router.get("/classroom/presenter/{secret}/lab/")
def presenter_lab(secret: str, request: Request) -> Response:
    classroom = _classroom(request.app)
    if classroom is None or not access.is_presenter(secret, classroom.secret):
        return _forbidden()
    response = viser_page(request)
    response.headers.update(PRIVATE)
    return response


@router.websocket("/classroom/presenter/{secret}/lab")
async def presenter_socket(ws: WebSocket, secret: str) -> None:
    classroom = _classroom(ws.app)
    if classroom is None or not access.is_presenter(secret, classroom.secret):
        await ws.close()  # before the handshake: uvicorn answers 403
        return
    await relay(ws, classroom.lab.port("present"), gated=False)  # the presenter always gets in


@router.get("/classroom/presenter/{secret}")
def presenter_without_slash(secret: str, request: Request) -> Response:
    classroom = _classroom(request.app)
    if classroom is None or not access.is_presenter(secret, classroom.secret):
        return _forbidden()
    return RedirectResponse(f"{secret}/", headers=PRIVATE)  # then trades it for the cookie


@router.get("/classroom/presenter")
@router.get("/classroom/presenter/{rest:path}")
def presenter_without_secret(rest: str = "") -> Response:  # noqa: ARG001 - whatever the path, the same 403
    """Anything else under /classroom/presenter: the 403 page (no hint of what exists)."""
    return _forbidden()


@router.websocket("/classroom/presenter")
@router.websocket("/classroom/presenter/{rest:path}")
async def presenter_socket_without_secret(ws: WebSocket, rest: str = "") -> None:  # noqa: ARG001 - any path
    await ws.close()
