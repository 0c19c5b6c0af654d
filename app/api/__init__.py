"""The JSON API of shared/API.md: thin routers that translate JSON to solver calls."""

from fastapi import FastAPI

from app.api import check, health


def install(app: FastAPI) -> None:
    """Add every API router and the error handlers to the app."""
    app.include_router(health.router)
    app.include_router(check.router)
