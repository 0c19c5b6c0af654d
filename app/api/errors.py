"""Every bad request becomes a 422 in FastAPI's `detail` list form, naming the field; never a 500."""

import contextlib
import logging
import math
from collections.abc import Iterator

import numpy as np
from fastapi import FastAPI, Request
from fastapi.exception_handlers import http_exception_handler
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException

from app.errors import NoSolutionError, ParameterError

log = logging.getLogger("rplab.api")


class RequestError(Exception):
    """A solver's refusal, located at the request field it comes from."""

    def __init__(self, loc: tuple[str, ...], msg: str, kind: str, value: object = None):
        super().__init__(msg)
        self.loc, self.msg, self.kind, self.value = loc, msg, kind, value


@contextlib.contextmanager
def blame(*where: str) -> Iterator[None]:
    """Turn solver errors into RequestErrors at body.<where>: a ParameterError adds its own field."""
    try:
        yield
    except ParameterError as exc:
        loc = ("body", *where, exc.field)
        raise RequestError(loc, f"{exc.field} must be {exc.rule}", "parameter_error", exc.value) from exc
    except NoSolutionError as exc:
        raise RequestError(("body", *where), str(exc), "no_solution") from exc
    except (ArithmeticError, ValueError) as exc:
        # Extreme but valid inputs (a near-singular M, Md = 5e-324) can break a solver's floating point;
        # logged with its traceback so that a real bug stays visible in the server's log.
        log.warning("solver failed numerically", exc_info=exc)
        raise RequestError(("body",), _overflow_message(exc), "no_solution") from exc


def finite(name: str, values) -> list | float:
    """The solver's numbers as JSON lists, or a 422 if a float overflowed for these inputs."""
    array = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(array)):
        raise RequestError(
            ("body",),
            f"The result {name} is not a finite number for these inputs (floating-point overflow); "
            "use smaller values.",
            "no_solution",
        )
    return array.tolist()


def json_safe(value: object) -> object:
    """The value with non-finite floats written as text, so the error response can always be sent."""
    if isinstance(value, float) and not math.isfinite(value):
        return "NaN" if math.isnan(value) else ("Infinity" if value > 0 else "-Infinity")
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if value is None or isinstance(value, str | int | float):
        return value
    return str(value)


def _detail(loc: tuple, msg: str, kind: str, value: object = None) -> dict:
    item = {"loc": list(loc), "msg": msg, "type": kind}
    if value is not None:
        item["input"] = json_safe(value)
    return item


def _unprocessable(items: list[dict]) -> JSONResponse:
    return JSONResponse(status_code=422, content={"detail": items})


async def validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    """FastAPI's 422 with its echo of the input made JSON-safe (NaN, Infinity, 1e400)."""
    return _unprocessable([json_safe(dict(error)) for error in exc.errors()])


async def request_error(request: Request, exc: RequestError) -> JSONResponse:
    """A solver refused the request: 422 naming the field and saying why."""
    return _unprocessable([_detail(exc.loc, exc.msg, exc.kind, exc.value)])


async def parameter_error(request: Request, exc: ParameterError) -> JSONResponse:
    """A ParameterError that no route located: the field it names, under body."""
    return _unprocessable(
        [_detail(("body", exc.field), f"{exc.field} must be {exc.rule}", "parameter_error", exc.value)]
    )


async def no_solution_error(request: Request, exc: NoSolutionError) -> JSONResponse:
    """A NoSolutionError that no route located: the request as a whole."""
    return _unprocessable([_detail(("body",), str(exc), "no_solution")])


def _overflow_message(exc: BaseException) -> str:
    return (
        f"The computation broke down in floating point for these inputs ({type(exc).__name__}: {exc}); "
        "use values of more moderate size."
    )


async def arithmetic_error(request: Request, exc: ArithmeticError) -> JSONResponse:
    """Valid but extreme inputs can overflow a solver outside blame(): 422 with the reason."""
    log.warning("solver failed numerically", exc_info=exc)
    return _unprocessable([_detail(("body",), _overflow_message(exc), "no_solution")])


async def unreadable_body(request: Request, exc: HTTPException):
    """A body that is not even text (bad UTF-8) is a mistyped body too: 422 like any bad JSON."""
    if exc.status_code == 400 and exc.detail == "There was an error parsing the body":
        return _unprocessable([_detail(("body",), "The body is not JSON text in UTF-8.", "json_invalid")])
    return await http_exception_handler(request, exc)


def install_handlers(app: FastAPI) -> None:
    """Register the 422 handlers on the app."""
    app.add_exception_handler(RequestValidationError, validation_error)
    app.add_exception_handler(RequestError, request_error)
    app.add_exception_handler(ParameterError, parameter_error)
    app.add_exception_handler(NoSolutionError, no_solution_error)
    app.add_exception_handler(ArithmeticError, arithmetic_error)
    app.add_exception_handler(HTTPException, unreadable_body)
