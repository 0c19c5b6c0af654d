"""create_app(): the FastAPI application, whose lifespan derives the model and owns the lab."""

import contextlib
from collections.abc import AsyncIterator

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware
from fastapi.staticfiles import StaticFiles

from app import ROOT, __version__
from app.settings import Settings
from app.warmup import warm_up


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the app: JSON API, exam page, static files and (optionally) the 3D lab."""
    settings = settings or Settings()

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        warm_up()
        lab = None
        if settings.lab:
            from app.lab import start_lab

            lab = start_lab(settings)
        app.state.lab = lab
        try:
            yield
        finally:
            if lab is not None:
                lab.stop()

    app = FastAPI(
        title="rplab",
        version=__version__,
        description="The RP robot of Robotics 2 (September 19, 2024): every exercise as a JSON API.",
        lifespan=lifespan,
        docs_url=None,
        redoc_url=None,
    )
    app.state.settings = settings
    app.state.lab = None
    if settings.cors_origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=list(settings.cors_origins),
            allow_methods=["GET", "POST"],
            allow_headers=["Content-Type"],
        )

    from app.api import install as install_api
    from app.lab.routes import router as lab_router
    from app.page import router as page_router

    install_api(app)
    app.include_router(lab_router)
    app.include_router(page_router)
    app.mount("/static", StaticFiles(directory=ROOT / "static"), name="static")
    return app


app = create_app()
