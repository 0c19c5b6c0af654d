"""Large float arrays straight from numpy to JSON bytes (orjson), skipping per-element validation.

Used by the routes whose answers are thousands of samples; the schema is still the route's
response_model, and tests check that these answers conform to it.
"""

import inspect
import struct
import typing
from collections import OrderedDict
from collections.abc import Callable, Coroutine
from typing import Any

import numpy as np
import orjson
from fastapi import Request
from fastapi.responses import Response
from fastapi.routing import APIRoute
from pydantic import BaseModel

from app.api.errors import finite


class FastJSONResponse(Response):
    media_type = "application/json"

    def render(self, content: object) -> bytes:
        if isinstance(content, bytes):  # an answer serialized before (AnswerCache)
            return content
        return orjson.dumps(content, option=orjson.OPT_SERIALIZE_NUMPY)


def exact(*values: float) -> bytes:
    """A key for these numbers bit for bit: 0.0 and -0.0 are equal floats, but answer differently."""
    return struct.pack(f"{len(values)}d", *values)


class AnswerCache:
    """The JSON bytes of a pure solver's recent answers, by the exact numbers they were asked for.

    A class asks the same few questions (the page's defaults, the lab's trajectory) over and over:
    a repeat costs a dictionary lookup instead of the numerics and the serialization of thousands
    of samples. Bounded, least recently used first out; an answer that raised is never kept.
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self.answers: OrderedDict[bytes, bytes] = OrderedDict()

    def get(self, key: bytes, answer: Callable[[], dict]) -> FastJSONResponse:
        """The cached answer for key, or answer() serialized, kept and returned."""
        body = self.answers.get(key)
        if body is None:
            response = FastJSONResponse(answer())
            self.answers[key] = response.body
            if len(self.answers) > self.size:
                self.answers.popitem(last=False)
            return response
        self.answers.move_to_end(key)
        return FastJSONResponse(body)


def checked(name: str, values) -> np.ndarray:
    """The array itself, after the same finiteness check as errors.finite (a 422 on overflow)."""
    array = np.ascontiguousarray(values, dtype=float)
    if not np.isfinite(array).all():  # the method: np.all's Python wrapper costs more on small arrays
        finite(name, array)  # raises the 422 that names the result
    return array


def all_checked(named: dict[str, object]) -> dict[str, np.ndarray]:
    """Each array as checked() gives it, the finiteness of all of them tested at once.

    On a handful of tiny arrays (Ex. 1's terms) a check each cost more than the numerics; the
    first one that is not finite, in order, is the one the 422 names, as with checked().
    """
    arrays = {name: np.ascontiguousarray(values, dtype=float) for name, values in named.items()}
    if not np.isfinite(np.concatenate([array.ravel() for array in arrays.values()])).all():
        for name, array in arrays.items():
            checked(name, array)
    return arrays


class BodyOnce(APIRoute):
    """A route whose one argument is its JSON body, read by pydantic straight from the bytes.

    FastAPI decodes the JSON to Python objects, parses the content type and solves the route's
    dependencies before pydantic reads those objects again: on a compute route that cost as much as
    a health check. A body this does not accept as it stands (a bad field, another content type, no
    body) goes FastAPI's own way, so every refusal is FastAPI's 422 to the letter. Any other route
    is served as APIRoute serves it.
    """

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()
        self.reads_bytes = False
        d, field = self.dependant, self.body_field
        model = field.field_info.annotation if field is not None else None
        if not (
            field is not None
            and d.body_params == [field]
            and not (d.path_params or d.query_params or d.header_params or d.cookie_params)
            and not d.dependencies
            and isinstance(model, type)
            and issubclass(model, BaseModel)
            and inspect.iscoroutinefunction(self.endpoint)
            # an answer made a response by the route itself: FastAPI's serializing it is skipped either way
            and _is_response(typing.get_type_hints(self.endpoint).get("return"))
        ):
            return handler
        self.reads_bytes = True
        endpoint, name, validate = self.endpoint, field.name, model.model_validate_json

        async def body_once(request: Request) -> Response:
            if request.headers.get("content-type") == "application/json":
                try:
                    body = validate(await request.body())
                except ValueError:  # pydantic's ValidationError among them
                    return await handler(request)  # the body, kept by the request, read again
                return await endpoint(**{name: body})
            return await handler(request)

        return body_once


def _is_response(annotation: object) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, Response)
