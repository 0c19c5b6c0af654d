"""The JSON API (its contract served at /docs): thin routers that translate JSON to solver calls."""

from fastapi import FastAPI

from app.api import (
    check,
    docs,
    errors,
    ex1,
    ex2,
    ex3,
    ex4,
    ex5,
    exam_robot,
    health,
    robot_exercises,
    robots,
    share,
    variants,
)


def install(app: FastAPI) -> None:
    """Add every API router, the offline docs and the 422 error handlers to the app."""
    errors.install_handlers(app)
    app.include_router(health.router)
    app.include_router(exam_robot.router)
    for exercise in (ex1, ex2, ex3, ex4, ex5):
        app.include_router(exercise.router)
    app.include_router(robots.router)
    app.include_router(robot_exercises.router)
    app.include_router(share.router)
    app.include_router(check.router)
    app.include_router(variants.router)
    docs.install_docs(app)
