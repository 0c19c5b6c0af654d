"""The site's own bar: the few places a student goes, the same on every page, the one favicon, and
the versioned address of every static file.

Every adapter's pages share it (the exam page, the API docs, the classroom's, the variants', the
lab's own page): so it sits below them all, and none of them imports another for it.
"""

import hashlib
import html

from app import ROOT

IMMUTABLE = "public, max-age=31536000, immutable"  # Cache-Control of a versioned address

# (address, name): the exam, the workbench, practice, the variants, how a classroom starts, the API.
PLACES = (
    ("/", "Exam"),
    ("/robots/", "Robots"),
    ("/practice/", "Practice"),
    ("/variants/", "Variants"),
    ("/classroom/how-to/", "Classroom"),
    ("/docs", "API docs"),
)


def asset_version(name: str) -> str:
    """A short hash of static/<name>, appended to its URL so a changed file is fetched anew."""
    return hashlib.sha256((ROOT / "static" / name).read_bytes()).hexdigest()[:12]


def static_url(name: str) -> str:
    """/static/<name> with its content hash, so the browser may keep it until the file changes."""
    return f"/static/{name}?v={asset_version(name)}"


def head_links() -> str:
    """The favicon and the bar's stylesheet, for every page's <head>."""
    return (
        f'<link rel="icon" href="{static_url("favicon.svg")}" type="image/svg+xml">'
        f'<link rel="stylesheet" href="{static_url("site.css")}">'
    )


def site_bar(current: str = "") -> str:
    """The bar above every page; `current` is the address of the place this page belongs to."""
    here = ' aria-current="page"'
    items = "".join(
        f'<li><a href="{href}"{here if href == current else ""}>{html.escape(name)}</a></li>'
        for href, name in PLACES
    )
    return f'<nav class="sitebar" aria-label="Site"><span class="brand">rplab</span><ul>{items}</ul></nav>'
