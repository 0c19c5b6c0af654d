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

from app.errors import NoSolutionError, ParameterError, RequestError
from app.workers import Busy, TimeLimit, WorkerFailed

log = logging.getLogger("rplab.api")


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


ECHO_CHARS = 200  # characters of an echoed string
ECHO_ITEMS = 10  # items of an echoed list or object
ECHO_DEPTH = 4  # levels of an echoed list or object
ECHO_LOC = 32  # parts of an error's location
ECHO_ERRORS = 20  # errors listed in one 422


def _text(value: str, limit: int = ECHO_CHARS) -> str:
    """A string as the answer may repeat it: truncated, lone surrogates written as escapes."""
    cut = value[:limit] + (f"... ({len(value)} characters)" if len(value) > limit else "")
    return cut.encode("utf-8", "backslashreplace").decode("utf-8")


def json_safe(value: object, depth: int = 0) -> object:
    """The value as an error may echo it: JSON-safe (NaN, surrogates, huge integers), short, never deep."""
    if isinstance(value, float) and not math.isfinite(value):
        return "NaN" if math.isnan(value) else ("Infinity" if value > 0 else "-Infinity")
    if value is None or isinstance(value, bool | float):
        return value
    if isinstance(value, int):
        return value if value.bit_length() <= 64 else f"an integer of {value.bit_length()} bits"
    if isinstance(value, str):
        return _text(value)
    if isinstance(value, dict | list | tuple) and depth >= ECHO_DEPTH:
        return f"... ({len(value)} items, nested deeper than {ECHO_DEPTH} levels)"
    if isinstance(value, dict):
        items = list(value.items())
        out = {_text(str(k)): json_safe(v, depth + 1) for k, v in items[:ECHO_ITEMS]}
        if len(items) > ECHO_ITEMS:
            out["..."] = f"{len(items) - ECHO_ITEMS} more items"
        return out
    if isinstance(value, list | tuple):
        out = [json_safe(v, depth + 1) for v in value[:ECHO_ITEMS]]
        if len(value) > ECHO_ITEMS:
            out.append(f"... {len(value) - ECHO_ITEMS} more items")
        return out
    return _text(str(value))


def _error_item(error: dict) -> dict:
    """One of pydantic's errors, safe to send: its location in full (bounded), the rest echoed."""
    item = {key: json_safe(value, 1) for key, value in error.items() if key != "loc"}
    if "loc" in error:
        item["loc"] = [
            part if isinstance(part, int) else _text(str(part)) for part in error["loc"][:ECHO_LOC]
        ]
    return item


def _detail(loc: tuple, msg: str, kind: str, value: object = None) -> dict:
    item = {"loc": list(loc), "msg": msg, "type": kind}
    if value is not None:
        item["input"] = json_safe(value)
    return item


def _unprocessable(items: list[dict]) -> JSONResponse:
    return JSONResponse(status_code=422, content={"detail": items})


# FastAPI calls every exception handler with (request, exc): these answer from exc alone.
async def validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:  # noqa: ARG001
    """FastAPI's 422 with its echo of the input made JSON-safe (NaN, 1e400, surrogates) and truncated."""
    errors = exc.errors()
    items = [_error_item(dict(error)) for error in errors[:ECHO_ERRORS]]
    if len(errors) > ECHO_ERRORS:
        items.append(
            {"loc": ["body"], "msg": f"... and {len(errors) - ECHO_ERRORS} more errors", "type": "more"}
        )
    return _unprocessable(items)


async def request_error(request: Request, exc: RequestError) -> JSONResponse:  # noqa: ARG001
    """A solver refused the request: 422 naming the field and saying why."""
    return _unprocessable([_detail(exc.loc, exc.msg, exc.kind, exc.value)])


async def parameter_error(request: Request, exc: ParameterError) -> JSONResponse:  # noqa: ARG001
    """A ParameterError that no route located: the field it names, under body."""
    return _unprocessable(
        [_detail(("body", exc.field), f"{exc.field} must be {exc.rule}", "parameter_error", exc.value)]
    )


async def no_solution_error(request: Request, exc: NoSolutionError) -> JSONResponse:  # noqa: ARG001
    """A NoSolutionError that no route located: the request as a whole."""
    return _unprocessable([_detail(("body",), str(exc), "no_solution")])


def _overflow_message(exc: BaseException) -> str:
    return (
        f"The computation broke down in floating point for these inputs ({type(exc).__name__}: {exc}); "
        "use values of more moderate size."
    )


async def arithmetic_error(request: Request, exc: ArithmeticError) -> JSONResponse:  # noqa: ARG001
    """Valid but extreme inputs can overflow a solver outside blame(): 422 with the reason."""
    log.warning("solver failed numerically", exc_info=exc)
    return _unprocessable([_detail(("body",), _overflow_message(exc), "no_solution")])


async def unreadable_body(request: Request, exc: HTTPException):
    """A body that is not even text (bad UTF-8) is a mistyped body too: 422 like any bad JSON."""
    if exc.status_code == 400 and exc.detail == "There was an error parsing the body":
        return _unprocessable(
            [
                _detail(
                    ("body",),
                    "The body is not JSON text in UTF-8 (or it is nested too deeply).",
                    "json_invalid",
                )
            ]
        )
    return await http_exception_handler(request, exc)


async def busy(request: Request, exc: Busy) -> JSONResponse:  # noqa: ARG001
    """A bounded worker pool is full: 503 at once, with when to retry (docs/api.md, "Errors")."""
    return JSONResponse(
        status_code=503, content={"detail": str(exc)}, headers={"Retry-After": str(exc.retry_after)}
    )


async def time_limit(request: Request, exc: TimeLimit) -> JSONResponse:  # noqa: ARG001
    """A job on these inputs ran past its time limit: they are what makes it too costly, a 422."""
    return _unprocessable([_detail(("body",), f"{exc}; use smaller or simpler inputs.", "time_limit")])


async def worker_failed(request: Request, exc: WorkerFailed) -> JSONResponse:  # noqa: ARG001
    """A worker process died under a job: logged (rate-limited), answered 503 so the client retries."""
    log.warning("a worker process failed: %s", exc)
    return JSONResponse(
        status_code=503,
        content={"detail": "A worker process failed while computing this; please try again."},
        headers={"Retry-After": "1"},
    )


def install_handlers(app: FastAPI) -> None:
    """Register the 422 and 503 handlers on the app."""
    app.add_exception_handler(Busy, busy)
    app.add_exception_handler(TimeLimit, time_limit)
    app.add_exception_handler(WorkerFailed, worker_failed)
    app.add_exception_handler(RequestValidationError, validation_error)
    app.add_exception_handler(RequestError, request_error)
    app.add_exception_handler(ParameterError, parameter_error)
    app.add_exception_handler(NoSolutionError, no_solution_error)
    app.add_exception_handler(ArithmeticError, arithmetic_error)
    app.add_exception_handler(HTTPException, unreadable_body)
