"""The robot lab through the app's own port: /lab/robot/<preset>/ and /lab/robot/?d=<token>.

The shareable form ``?d=`` (app.robots.share) redirects to ``/lab/robot/d/<token>/``, because Viser's
client opens the websocket of its page's path and drops the query (app.services.lab_address). Before
the page is served or the websocket relayed, the robot is validated and its model derived (in the
API's bounded derivation queue), so a bad link gets a clear 422 and never reaches the lab; a robot too
large to derive gets its numeric lab (app.lab.robot_panel).
"""

import asyncio
import html
from urllib.parse import urlencode

from fastapi import APIRouter, Request, WebSocket
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse, Response

from app import robots
from app.lab import ROBOT_LAB
from app.lab.proxy import NOT_RUNNING, relay, viser_page
from app.robots import share
from app.services import descriptions
from app.services.lab_address import PREFIX, spec_at
from app.services.models import client_of, model_of
from app.workers import Busy

router = APIRouter()


class LabRefused(Exception):
    """This robot has no lab: status, the field at fault and the rule it breaks."""

    def __init__(self, status: int, field: str, rule: str, headers: dict | None = None, where: str = "path"):
        self.status, self.field, self.rule, self.headers = status, field, rule, headers or {}
        self.where = where  # "path" or "query": where the robot was given
        super().__init__(f"{field}: {rule}")

    @property
    def loc(self) -> list:
        """The field as the API's error locations: 'links[0].mass' -> [where, 'links', 0, 'mass']."""
        out: list = [self.where]
        for part in self.field.replace("]", "").split("."):
            name, *indices = part.split("[")
            out += [name, *(int(i) for i in indices if i.isdigit())]
        return out


async def ready_robot(path: str, client: str = "") -> robots.Description:
    """The robot at a lab path, validated, derived and compiled (unless too large to derive); LabRefused otherwise."""
    try:
        d = await descriptions.description(spec_at(path))
    except robots.DescriptionError as error:
        status = 404 if error.rule.startswith("unknown preset") else 422
        raise LabRefused(status, error.field, error.rule) from None
    except Busy as error:
        raise LabRefused(503, "robot", str(error), {"Retry-After": str(error.retry_after)}) from None
    try:
        await model_of(d, client, numeric=True)
    except robots.Intractable:
        return d  # too large to derive: its lab computes M, c, g, tau by Newton-Euler
    except Busy as error:
        raise LabRefused(503, "robot", str(error), {"Retry-After": str(error.retry_after)}) from None
    await asyncio.to_thread(robots.compiled, d)
    return d


def refusal(request: Request, error: LabRefused) -> Response:
    """A readable page for a browser (the lab is often in an iframe), the API's error JSON otherwise."""
    if "text/html" in request.headers.get("accept", ""):
        body = (
            "<!doctype html><html lang='en'><head><meta charset='utf-8'><title>No robot lab here</title>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'></head>"
            "<body style='font-family:system-ui,sans-serif;margin:1.5rem;max-width:40rem;line-height:1.45'>"
            "<h1 style='font-size:1.3rem'>This robot has no lab</h1>"
            f"<p role='alert'><b>{html.escape(error.field)}</b>: {html.escape(error.rule)}</p>"
            f"<p>Open a preset, e.g. <a href='{PREFIX}/3R/'>{PREFIX}/3R/</a>, or describe a robot on "
            "<a href='/robots/' target='_top'>the robots page</a> and use its shared link.</p>"
            "</body></html>"
        )
        return HTMLResponse(body, status_code=error.status, headers=error.headers)
    detail = [{"loc": error.loc, "msg": error.rule, "type": "description_error"}]
    return JSONResponse({"detail": detail}, status_code=error.status, headers=error.headers)


async def _page(request: Request) -> Response:
    if getattr(request.app.state, "lab", None) is None:
        return viser_page(request)  # the 503 of a server started without the lab
    try:
        await ready_robot(request.url.path, client_of(request))
    except LabRefused as error:
        return refusal(request, error)
    return viser_page(request)


@router.get(f"{PREFIX}/", include_in_schema=False)
async def robot_lab_shared(request: Request, d: str | None = None) -> Response:
    """/lab/robot/?d=<token>: a shared description's lab (redirected to the path form)."""
    if d is None:
        return refusal(
            request,
            LabRefused(
                422,
                share.FIELD,
                f"required: a shared robot link; presets: {', '.join(robots.PRESETS)}",
                where="query",
            ),
        )
    try:
        share.decode_json(d)  # only the token's shape here; the path form validates the robot
    except robots.DescriptionError as error:
        return refusal(request, LabRefused(422, error.field, error.rule, where="query"))
    query = urlencode([(k, v) for k, v in request.query_params.multi_items() if k != share.FIELD])
    return RedirectResponse(f"{PREFIX}/d/{d}/" + (f"?{query}" if query else ""), status_code=307)


# The routes below match the path; the page and the proxy read the robot from the path themselves.
@router.get(f"{PREFIX}/d/{{token}}/", include_in_schema=False)
async def robot_lab_described(token: str, request: Request) -> Response:  # noqa: ARG001
    """The lab of a described robot, its description in the path (a shared link)."""
    return await _page(request)


@router.get(f"{PREFIX}/{{preset}}/", include_in_schema=False)
async def robot_lab_preset(preset: str, request: Request) -> Response:  # noqa: ARG001
    """The lab of a preset robot, e.g. /lab/robot/3R/."""
    return await _page(request)


@router.websocket(f"{PREFIX}/d/{{token}}")
async def robot_lab_described_socket(ws: WebSocket, token: str) -> None:  # noqa: ARG001
    await _proxy(ws)


@router.websocket(f"{PREFIX}/{{preset}}")
async def robot_lab_preset_socket(ws: WebSocket, preset: str) -> None:  # noqa: ARG001
    await _proxy(ws)


async def _proxy(ws: WebSocket) -> None:
    """Relay a tab to the robot lab's Viser server, with the path that names its robot."""
    lab = getattr(ws.app.state, "lab", None)
    if lab is None:
        await ws.close(code=1008, reason=NOT_RUNNING)
        return
    try:
        await ready_robot(ws.url.path, client_of(ws))
    except LabRefused as error:
        # Accepted first, so the tab is told why (a close before accept is a bare HTTP 403).
        protocols = list(ws.scope.get("subprotocols", []))
        await ws.accept(subprotocol=protocols[0] if protocols else None)
        reason = f"{error.field}: {error.rule}".encode()[:123].decode(errors="ignore")
        await ws.close(code=1008, reason=reason)  # a close reason is at most 123 bytes
        return
    await relay(ws, lab.port(ROBOT_LAB), path=ws.url.path)
