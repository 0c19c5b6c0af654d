"""The JSON API (its contract served at /docs): thin routers that translate JSON to solver calls."""

from fastapi import FastAPI

from app.api import (
    check,
    collision,
    control,
    control_regulation,
    docs,
    errors,
    ex1,
    ex2,
    ex3,
    ex4,
    ex5,
    exam_robot,
    health,
    interaction,
    robot_exercises,
    robots,
    share,
    underactuated,
    variants,
)

ROUTERS = (
    health,
    exam_robot,
    ex1,
    ex2,
    ex3,
    ex4,
    ex5,
    robots,
    robot_exercises,
    share,
    check,
    variants,
    collision,
    control,
    interaction,
    control_regulation,
    underactuated,
)


def install(app: FastAPI) -> None:
    """Add every API route, the offline docs and the 422 error handlers to the app."""
    errors.install_handlers(app)
    # The routes themselves, not the routers: FastAPI matches an included router as a router of
    # its own (every router before it tried in turn, then the route matched again inside the one
    # found), which cost a compute route's request more than its answer. These routers add nothing
    # an include would (no prefix, dependencies or responses; their tags are on their routes).
    for module in ROUTERS:
        app.router.routes.extend(module.router.routes)
    docs.install_docs(app)
