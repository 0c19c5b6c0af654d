"""create_app(): the FastAPI application, whose lifespan starts the warm-up and owns the lab.

In classroom mode the lifespan wraps the lab in a classroom (``app.lab.classroom``): the lab is started
first and knows nothing of it. Each of `rplab serve --workers N` processes builds the same app
(app.starting), its settings handed over by the serving process in the environment.
"""

import contextlib
import os
from collections.abc import AsyncIterator

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware

from app import ROOT, __version__, workers
from app.api import install as install_api
from app.api.body_limit import BodyLimit
from app.api.lecturer import router as lecturer_router
from app.api.redundancy import router as redundancy_router
from app.compression import KeptCompression
from app.head import HeadAsGet
from app.lab import start_lab
from app.lab.classroom.room import start_classroom
from app.lab.classroom.routes import router as classroom_router
from app.lab.routes import router as lab_router
from app.page import router as page_router
from app.page.exam_routes import router as exam_pages_router
from app.page.robot_routes import router as robot_pages_router
from app.page.variants import router as variants_page_router
from app.settings import Settings
from app.static_files import StaticAssets
from app.warmup import WarmGate, start_warming


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the app: JSON API, exam page, static files and (optionally) the 3D lab."""
    settings = settings or Settings()

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        workers.open_all()
        start_warming()  # in the background: the port answers first, WarmGate holds what needs it
        lab = classroom = None
        if settings.lab:
            lab = start_lab(settings)
        if lab is not None and settings.classroom:
            classroom = start_classroom(app, lab, settings)
        app.state.lab, app.state.classroom = lab, classroom
        try:
            yield
        finally:
            if classroom is not None:
                # The hub lives on this loop: close it before the room server stops (which would
                # otherwise wait for the hub's close handshake in vain).
                await classroom.hub.close()
                classroom.stop()
            if lab is not None:
                lab.stop()
            workers.close_all()  # a job still running must not hold the process's exit

    app = FastAPI(
        title="rplab",
        version=__version__,
        description="The RP robot of Robotics 2 (September 19, 2024): every exercise as a JSON API.",
        lifespan=lifespan,
        docs_url=None,
        redoc_url=None,
        # No OpenTelemetry here: FastAPI's own would look up three providers in every request (an
        # older FastAPI keeps the unknown argument in `extra`, unused).
        telemetry={"tracing": False, "metrics": False, "logs": False, "operation_spans": False},
    )
    app.state.settings = settings
    app.state.lab = app.state.classroom = None
    app.add_middleware(WarmGate)
    app.add_middleware(WorkerHeader)
    # Text responses compressed, each distinct body once (the page: 300 kB, 32 kB gzipped); the lab
    # page comes pre-gzipped.
    app.add_middleware(KeptCompression, minimum_size=1024)
    if settings.cors_origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=list(settings.cors_origins),
            allow_methods=["GET", "POST"],
            allow_headers=["Content-Type"],
        )

    app.add_middleware(BodyLimit, limit=settings.max_body_bytes)
    install_api(app)
    app.include_router(lab_router)
    app.include_router(classroom_router)
    app.include_router(lecturer_router)
    app.include_router(page_router)
    app.include_router(variants_page_router)
    app.include_router(robot_pages_router)
    app.include_router(exam_pages_router)
    app.include_router(redundancy_router)
    app.mount("/static", StaticAssets(directory=ROOT / "static"), name="static")
    app.add_middleware(HeadAsGet)  # outermost: HEAD gets every GET route's headers
    return app


class WorkerHeader:
    """Every response and websocket handshake says which process answered (X-Rplab-Worker: pid)."""

    def __init__(self, app):
        self.app = app
        self.header = (b"x-rplab-worker", str(os.getpid()).encode())

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)

        async def send_with_header(message):
            if message["type"] in (
                "http.response.start",
                "websocket.accept",
                "websocket.http.response.start",
            ):
                message = {**message, "headers": [*message.get("headers", ()), self.header]}
            await send(message)

        await self.app(scope, receive, send_with_header)


app = create_app()
