"""Large float arrays straight from numpy to JSON bytes (orjson), skipping per-element validation.

Used by the routes whose answers are thousands of samples; the schema is still the route's
response_model, and tests check that these answers conform to it.
"""

import struct
from collections import OrderedDict
from collections.abc import Callable

import numpy as np
import orjson
from fastapi.responses import Response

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
            body = FastJSONResponse(answer()).body
            self.answers[key] = body
            if len(self.answers) > self.size:
                self.answers.popitem(last=False)
        else:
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
