"""The lab page's response (built by app.services.lab_page): cacheable by its ETag.

The exam page asks for ``?v=<version>``, which may be kept for good; any other request revalidates
(a 304 costs no download).
"""

from fastapi import Request
from fastapi.responses import Response

from app.services.lab_page import client_page, lab_title
from app.site import IMMUTABLE


def client_response(request: Request) -> Response:
    """The lab page for this request: 304 when the browser has it, long-cached when versioned."""
    page = client_page(lab_title(request.url.path))
    etag = f'"{page.etag}"'
    versioned = request.query_params.get("v") == page.etag
    headers = {
        "ETag": etag,
        "Cache-Control": IMMUTABLE if versioned else "no-cache",
        "Vary": "Accept-Encoding",
    }
    if etag in request.headers.get("if-none-match", ""):
        return Response(status_code=304, headers=headers)
    if "gzip" in request.headers.get("accept-encoding", ""):
        headers["Content-Encoding"] = "gzip"
        return Response(page.zipped, media_type="text/html; charset=utf-8", headers=headers)
    return Response(page.plain, media_type="text/html; charset=utf-8", headers=headers)
