"""Large float arrays straight from numpy to JSON bytes (orjson), skipping per-element validation.

Used by the routes whose answers are thousands of samples; the schema is still the route's
response_model, and tests check that these answers conform to it.
"""

import numpy as np
import orjson
from fastapi.responses import Response

from app.api.errors import finite


class FastJSONResponse(Response):
    media_type = "application/json"

    def render(self, content: object) -> bytes:
        return orjson.dumps(content, option=orjson.OPT_SERIALIZE_NUMPY)


def checked(name: str, values) -> np.ndarray:
    """The array itself, after the same finiteness check as errors.finite (a 422 on overflow)."""
    array = np.ascontiguousarray(values, dtype=float)
    if not np.all(np.isfinite(array)):
        finite(name, array)  # raises the 422 that names the result
    return array
