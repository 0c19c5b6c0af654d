"""Viser's client page as rplab serves it: titled per lab, wrapped by static/lab/, cacheable.

Viser's own widgets leave sliders and number boxes unlabelled, icon buttons nameless and folder
headers unreachable by keyboard; ``static/lab/lab.js`` fixes that from our side (wrapping, since
Viser's client cannot be themed that far) and ``static/lab/lab.css`` sets contrast and type sizes.
The page is identified by a hash of its bytes, its version: the exam page embeds each lab at
``?v=<version>`` and the lab serves the page under that ETag, so both share this module.
"""

import gzip
import hashlib
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import viser

from app.site import asset_version

VISER_INDEX = Path(viser.__file__).parent / "client" / "build" / "index.html"
WRAPPER = ("lab/lab.css", "lab/lab.js")
# Runs before Viser's app: keeps the page's own address, so a reload is served from the cache.
ADDRESS_SCRIPT = "lab/address.js"
# Viser's own icon (its logo, a data: URL) gives way to the site's.
VISER_ICON = re.compile(r'<link\s+rel="icon"\s+href="data:[^"]*"\s*/?>')
LAB_TITLES = {
    "all": "3D lab · all five exercises",
    "ex1": "3D lab · Exercise 1 · dynamic model",
    "ex2": "3D lab · Exercise 2 · momentum integral",
    "ex3": "3D lab · Exercise 3 · optimal velocity",
    "ex4": "3D lab · Exercise 4 · force control",
    "ex5": "3D lab · Exercise 5 · minimum time",
}


@dataclass(frozen=True)
class ClientPage:
    plain: bytes
    zipped: bytes
    etag: str


def lab_title(path: str) -> str:
    """The browser title of the lab at `path` (/lab/ex5/ -> 'Exercise 5 ...')."""
    match = re.fullmatch(r"/lab/(ex[1-5])/?", path)
    if match:
        return LAB_TITLES[match.group(1)] + " · rplab"
    if path.startswith("/classroom"):
        return "3D lab · classroom · rplab"
    if path.startswith("/lab/robot"):
        return "3D lab · a robot from its DH table · rplab"
    return LAB_TITLES["all"] + " · rplab"


@cache
def client_page(title: str) -> ClientPage:
    """Viser's page with our title, stylesheet and script in its head (built once per title)."""
    html = VISER_INDEX.read_text(encoding="utf-8")
    css, js = WRAPPER
    head = (
        f'<link rel="stylesheet" href="/static/{css}?v={asset_version(css)}">'
        f'<script defer src="/static/{js}?v={asset_version(js)}"></script>'
        f'<script src="/static/{ADDRESS_SCRIPT}?v={asset_version(ADDRESS_SCRIPT)}"></script>'
        f'<link rel="icon" href="/static/favicon.svg?v={asset_version("favicon.svg")}" type="image/svg+xml">'
    )
    html = html.replace("<title>Viser</title>", f"<title>{title}</title>", 1)
    html = VISER_ICON.sub("", html, count=1)
    html = html.replace("</head>", head + "</head>", 1)
    plain = html.encode("utf-8")
    etag = hashlib.sha256(plain).hexdigest()[:16]
    return ClientPage(plain, gzip.compress(plain, compresslevel=6), etag)


def lab_version(path: str = "/lab/") -> str:
    """The version the exam page puts in a lab's URL (?v=...), so that URL can be cached for good."""
    return client_page(lab_title(path)).etag
