"""The lab through the app's own port: Viser's client page under /lab/... and its websocket proxied.

Viser's client derives its websocket URL from its page path (page /lab/ex5/ -> ws /lab/ex5), so the
path names the lab: /lab/ offers all five exercises, /lab/ex1/ ... /lab/ex5/ one each. The relay
(``app.lab.proxy``) forwards frames both ways; the internal Viser ports never reach the user.
"""

from fastapi import APIRouter, HTTPException, Request, WebSocket
from fastapi.responses import Response

from app.lab.proxy import NOT_RUNNING, relay, viser_page
from app.lab.robot_routes import router as robot_router

router = APIRouter()
router.include_router(robot_router)  # before /lab/{name}/, which would take /lab/robot/

LAB_NAMES = ("all", "ex1", "ex2", "ex3", "ex4", "ex5")


@router.get("/lab/", include_in_schema=False)
def lab_all(request: Request) -> Response:
    """The lab with all five exercises (choose one in the panel)."""
    return viser_page(request)


@router.get("/lab/{name}/", include_in_schema=False)
def lab_one(name: str, request: Request) -> Response:
    """The lab of one exercise, e.g. /lab/ex4/ (the exam page embeds these)."""
    if name not in LAB_NAMES or name == "all":
        raise HTTPException(status_code=404, detail=f"No lab named {name!r}; use ex1 ... ex5.")
    return viser_page(request)


@router.websocket("/lab")
async def lab_all_socket(ws: WebSocket) -> None:
    await _proxy(ws, "all")


@router.websocket("/lab/{name}")
async def lab_one_socket(ws: WebSocket, name: str) -> None:
    await _proxy(ws, name if name != "all" else "")


async def _proxy(ws: WebSocket, name: str) -> None:
    """Relay one browser tab's websocket to the Viser server of lab `name`."""
    lab = getattr(ws.app.state, "lab", None)
    if lab is None or name not in LAB_NAMES:
        await ws.close(code=1008, reason=NOT_RUNNING if lab is None else f"no lab named {name!r}")
        return
    await relay(ws, lab.port(name))
