"""Large float arrays straight from numpy to JSON bytes (orjson), skipping per-element validation.

Used by the routes whose answers are thousands of samples; the schema is still the route's
response_model, and tests check that these answers conform to it.
"""

import functools
import inspect
import struct
import typing
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import numpy as np
import orjson
from fastapi.responses import Response
from fastapi.routing import APIRoute
from pydantic import BaseModel
from starlette.types import ASGIApp, Message, Receive, Scope, Send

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
    dependencies before pydantic reads those objects again, inside a Request and two exit stacks for
    dependencies these routes have none of: on a compute route that cost as much as a health check.
    Here the route's ASGI app reads the body itself. A body this does not accept as it stands (a bad
    field, another content type, a client gone before its end) goes FastAPI's own way, so every
    refusal is FastAPI's 422 to the letter; an error the endpoint raises goes to the app's exception
    handlers as it would from FastAPI's. Any other route is served as APIRoute serves it.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        field = self.body_field
        self.reads_bytes = self._one_body_argument()
        if self.reads_bytes and field is not None:
            self._name, self._validate = field.name, field.field_info.annotation.model_validate_json
            self.app = functools.partial(self._read_once, self.app)

    def _one_body_argument(self) -> bool:
        d, field = self.dependant, self.body_field
        model = field.field_info.annotation if field is not None else None
        return (
            field is not None
            and d.body_params == [field]
            and not (d.path_params or d.query_params or d.header_params or d.cookie_params)
            and not d.dependencies
            and isinstance(model, type)
            and issubclass(model, BaseModel)
            and inspect.iscoroutinefunction(self.endpoint)
            # an answer made a response by the route itself: FastAPI's serializing it is skipped either way
            and _is_response(typing.get_type_hints(self.endpoint).get("return"))
        )

    async def _read_once(self, fastapi_app: ASGIApp, scope: Scope, receive: Receive, send: Send) -> None:
        """The route's ASGI app: the JSON body validated from its bytes, the endpoint's response sent."""
        if _content_type(scope) != b"application/json":
            await fastapi_app(scope, receive, send)
            return
        body, last = await _whole_body(receive)
        if last is not None:  # the client left, or the body limit refused the body, before its end
            await fastapi_app(scope, _replay(body, receive, last), send)
            return
        try:
            argument = self._validate(body)
        except ValueError:  # pydantic's ValidationError among them
            await fastapi_app(scope, _replay(body, receive), send)
            return
        # an error the endpoint raises reaches the app's exception handlers (ExceptionMiddleware) as
        # it would from FastAPI's reading: only FastAPI's own exit stacks lie between, unused here
        response = await self.endpoint(**{self._name: argument})
        await response(scope, receive, send)


def _content_type(scope: Scope) -> bytes | None:
    """The request's first Content-Type header, as Starlette's Headers.get finds it."""
    for name, value in scope["headers"]:
        if name == b"content-type":
            return value
    return None


async def _whole_body(receive: Receive) -> tuple[bytes, Message | None]:
    """The body's bytes, and the message that ended them early (a disconnect), if one did."""
    chunks = []
    while True:
        message = await receive()
        if message["type"] != "http.request":
            return b"".join(chunks), message
        chunks.append(message.get("body", b""))
        if not message.get("more_body", False):
            return b"".join(chunks), None


def _replay(body: bytes, receive: Receive, last: Message | None = None) -> Receive:
    """A receive giving the bytes already read as one message, then `last`, then the client's own."""
    pending: list[Message] = [{"type": "http.request", "body": body, "more_body": last is not None}]
    if last is not None:
        pending.append(last)

    async def replayed() -> Message:
        return pending.pop(0) if pending else await receive()

    return replayed


def _is_response(annotation: object) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, Response)
