"""Interactive API docs at /docs (Swagger UI) and /redoc, served from local files: no CDN, no internet.

The Swagger UI and ReDoc bundles ship inside the fastapi-offline wheel; we only serve its static
folder. /docs is our own page around Swagger UI: the site's bar (a way back), a lang, a <main>
landmark, no deep links (Swagger nests them inside its route buttons) and a theme whose text meets
WCAG AA contrast (static/docs.css), so the page passes axe-core like the rest of the site.
"""

import html
from pathlib import Path

import fastapi_offline
from fastapi import APIRouter, FastAPI, Request
from fastapi.openapi.docs import get_redoc_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

from app.site import head_links, site_bar, static_url

ASSETS = Path(fastapi_offline.__file__).parent / "static"
ASSETS_URL = "/docs/assets"

router = APIRouter(include_in_schema=False)


@router.get("/docs", response_class=HTMLResponse)
def swagger_ui(request: Request) -> HTMLResponse:
    """Swagger UI over /openapi.json (started by static/docs.js; the online validator badge is off)."""
    root = request.scope.get("root_path", "")
    title = html.escape(f"{request.app.title} - JSON API")
    spec = html.escape(f"{root}{request.app.openapi_url}", quote=True)
    return HTMLResponse(
        '<!doctype html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{title}</title>{head_links()}"
        f'<link rel="stylesheet" href="{root}{ASSETS_URL}/swagger-ui.css">'
        f'<link rel="stylesheet" href="{static_url("docs.css")}"></head><body>'
        '<a class="skip" href="#main">Skip to the routes</a>'
        f"{site_bar('/docs')}"
        f'<main id="main"><h1 class="docs-title">{title}</h1>'
        '<p class="docs-note">Every route, its body and its answer; <b>Try it out</b> sends a request to '
        'this server. The same description as data: <a href="/openapi.json">/openapi.json</a>.</p>'
        f'<div id="swagger-ui" data-spec="{spec}"></div></main>'
        f'<script src="{root}{ASSETS_URL}/swagger-ui-bundle.js"></script>'
        f'<script src="{static_url("docs.js")}"></script></body></html>'
    )


@router.get("/redoc", response_class=HTMLResponse)
def redoc(request: Request) -> HTMLResponse:
    """ReDoc over /openapi.json, without Google fonts."""
    root = request.scope.get("root_path", "")
    return get_redoc_html(
        openapi_url=f"{root}{request.app.openapi_url}",
        title=f"{request.app.title} - JSON API",
        redoc_js_url=f"{root}{ASSETS_URL}/redoc.standalone.js",
        redoc_favicon_url=static_url("favicon.svg"),
        with_google_fonts=False,
    )


def install_docs(app: FastAPI) -> None:
    """Add /docs, /redoc and their local assets to the app."""
    app.include_router(router)
    app.mount(ASSETS_URL, StaticFiles(directory=ASSETS), name="docs-assets")
