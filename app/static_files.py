"""/static with a Cache-Control beside the ETag: kept for good under ?v=<its hash>, revalidated otherwise.

Without a Cache-Control a browser guesses how long a file stays fresh (from its Last-Modified) and
may show yesterday's script after an update; with ``no-cache`` it asks each time and gets a 304.
"""

from urllib.parse import parse_qs

from fastapi.staticfiles import StaticFiles

from app.site import IMMUTABLE, asset_version


class StaticAssets(StaticFiles):
    """StaticFiles whose answers say how long they may be kept."""

    async def get_response(self, path: str, scope):
        response = await super().get_response(path, scope)
        if response.status_code in (200, 304):
            asked = parse_qs(scope.get("query_string", b"").decode("latin-1")).get("v", [""])[0]
            current = asked and asset_version(path)  # hashed only when a version is asked for
            response.headers["Cache-Control"] = IMMUTABLE if asked and asked == current else "no-cache"
        return response
