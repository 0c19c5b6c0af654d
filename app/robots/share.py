"""A robot description in a URL: compact JSON -> zlib -> base64url, so a shared link survives restarts.

The token carries the whole description, so no server keeps state: any rplab
process (restarted or not) reads it back. Tokens are bounded in size both ways
(the text in the URL and the JSON it inflates to), and what they decode to is
validated like any other description (``robots.robot``). Used by the robot
pages (``/robots/custom?d=``) and the robot lab (``/lab/robot/?d=``).
"""

import base64
import binascii
import json
import re
import zlib

from app.robots.description import Description, DescriptionError
from app.robots.reader import describe

MAX_TOKEN_CHARS = 4096  # fits every browser's and proxy's URL limit with room to spare
MAX_JSON_BYTES = 32 * 1024  # a 6-joint description with long names is about 2 kB
FIELD = "d"  # the query parameter, and the field named in errors about the token itself

_TOKEN = re.compile(r"[A-Za-z0-9_-]+\Z")


def shared_part(source: dict) -> dict:
    """What a link needs to rebuild the robot: the description's JSON without derived bookkeeping."""
    return {k: v for k, v in source.items() if k != "fixed"}


def encode(description: Description | dict) -> str:
    """The URL token of a description (a validated Description, or its contract JSON)."""
    data = description.source if isinstance(description, Description) else description
    blob = json.dumps(shared_part(data), separators=(",", ":"), ensure_ascii=False).encode("utf-8")
    if len(blob) > MAX_JSON_BYTES:
        raise DescriptionError(FIELD, f"a description of at most {MAX_JSON_BYTES} bytes of JSON")
    token = base64.urlsafe_b64encode(zlib.compress(blob, 9)).rstrip(b"=").decode("ascii")
    if len(token) > MAX_TOKEN_CHARS:
        raise DescriptionError(FIELD, f"the shared link must be at most {MAX_TOKEN_CHARS} characters")
    return token


def decode_json(token: str) -> dict:
    """The JSON object a token carries, not yet validated as a robot; raises DescriptionError('d', rule)."""
    rule = "a robot link made by rplab (base64url of zlib-compressed JSON)"
    if not isinstance(token, str) or not token:
        raise DescriptionError(FIELD, f"required: {rule}")
    if len(token) > MAX_TOKEN_CHARS:
        raise DescriptionError(FIELD, f"at most {MAX_TOKEN_CHARS} characters")
    if not _TOKEN.match(token):
        raise DescriptionError(FIELD, f"{rule}: only letters, digits, '-' and '_'")
    try:
        packed = base64.urlsafe_b64decode(token + "=" * (-len(token) % 4))
        inflater = zlib.decompressobj()
        blob = inflater.decompress(packed, MAX_JSON_BYTES)
        if inflater.unconsumed_tail or not inflater.eof:
            raise DescriptionError(FIELD, f"{rule}, at most {MAX_JSON_BYTES} bytes of JSON once inflated")
        data = json.loads(blob.decode("utf-8"))
    except DescriptionError:
        raise
    except (binascii.Error, zlib.error, UnicodeDecodeError, ValueError, RecursionError):
        raise DescriptionError(FIELD, f"{rule}; this one is damaged or truncated") from None
    if not isinstance(data, dict):
        raise DescriptionError(FIELD, f"{rule}; this one holds no description object")
    return data


def decode(token: str) -> Description:
    """The validated robot of a token; raises DescriptionError naming 'd' or the description's field."""
    return describe(decode_json(token))
