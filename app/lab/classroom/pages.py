"""The classroom's two wrapper pages (HTML around one Viser frame) and the "room is full" page."""

import html

from app.site import head_links, site_bar

HEAD = (
    "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
    "<meta name='viewport' content='width=device-width, initial-scale=1'>"
    "<title>{title}</title>"
    + head_links()
    + "<link rel='stylesheet' href='/static/classroom/classroom.css'></head>"
)
HOW_TO = "/classroom/how-to/"


def students_page() -> str:
    """Follow (the shared session, read-only) or explore (an own lab from the presenter's values)."""
    return (
        HEAD.format(title="rplab · classroom")
        + "<body class='students'>"
        + site_bar(HOW_TO)
        + "<header><b>RP robot lab · classroom</b>"
        "<div class='modes' role='group' aria-label='mode'>"
        "<button id='follow' type='button' aria-pressed='true'>Follow the presenter</button>"
        "<button id='explore' type='button' aria-pressed='false'>Explore on my own</button></div>"
        "<span id='hint' aria-live='polite'>You see what the presenter shows.</span></header>"
        "<iframe id='view' title='The shared lab' src='/classroom/follow/'></iframe>"
        "<script type='module' src='/static/classroom/students.js'></script></body></html>"
    )


def presenter_page(students_url: str, qr_svg: str) -> str:
    """The students' URL and its QR code above the presenter's own lab (frame src is relative)."""
    url = html.escape(students_url)
    return (
        HEAD.format(title="rplab · presenter") + "<body class='presenter'>" + site_bar(HOW_TO) + "<header>"
        # Collapsible: once the room has joined, the lab gets the whole screen.
        "<details id='join-box' open><summary>Students' address and QR code</summary><div class='join'>"
        f"<div class='qr' role='img' aria-label='QR code of the students address'>{qr_svg}</div>"
        f"<div><b>Students, open</b><br><a id='students-url' href='{url}' target='_blank'>{url}</a>"
        "<br><span id='room'>…</span></div>"
        "<p>You drive: every slider, the exercise and play/pause/time/speed are mirrored to the room. "
        "Keep this page's address to yourself.</p></div></details></header>"
        "<iframe id='view' title='The presenter lab' src='lab/'></iframe>"
        "<script type='module' src='/static/classroom/presenter.js'></script></body></html>"
    )


def room_full_page(limit: int) -> str:
    return (
        HEAD.format(title="rplab · the room is full")
        + "<body class='full'>"
        + site_bar(HOW_TO)
        + "<main><h1>The room is full</h1>"
        f"<p>{limit} people are connected, the most this server accepts. "
        "Please try again in a moment.</p></main></body></html>"
    )


def _text_page(title: str, body: str) -> str:
    return (
        HEAD.format(title=html.escape(title))
        + "<body class='text'>"
        + site_bar(HOW_TO)
        + f"<main>{body}</main></body></html>"
    )


def presenter_refused_page() -> str:
    """What a presenter's address without its secret (or its cookie) gets: what to do, no secret hinted."""
    return _text_page(
        "rplab · presenter: not signed in",
        "<h1>This page is the presenter's</h1>"
        "<p>This browser has not opened the presenter's address yet (or opened it in another browser "
        "or a private window, whose cookie this one does not have).</p>"
        "<ul><li><b>Presenting?</b> Open the presenter's address that <code>rplab serve --classroom</code> "
        "printed (<code>…/classroom/presenter/SECRET/</code>) in this browser: it signs this browser in "
        "and comes back here.</li>"
        "<li><b>A student?</b> Open <a href='/classroom/'>the students' page</a>: it follows the "
        "presenter.</li></ul>"
        f"<p><a href='{HOW_TO}'>How a classroom works</a></p>",
    )


def how_to_page(students_url: str | None) -> str:
    """How a lecturer starts a classroom and how the room joins it; `students_url` when one runs here."""
    if students_url is None:
        running = "<p class='state'>This server runs <b>without</b> classroom mode: start one as below.</p>"
    else:
        url = html.escape(students_url)
        running = (
            f"<p class='state'>A classroom runs on this server: students open <a href='{url}'>{url}</a>.</p>"
        )
    return _text_page(
        "rplab · how a classroom works",
        "<h1>How a classroom works</h1>" + running + "<h2>The lecturer</h2><ol>"
        "<li>Start the server in classroom mode on a machine the room can reach: "
        "<code>rplab serve --classroom</code> (or <code>make classroom</code>). It prints two "
        "addresses: the <b>students' address</b> with its QR code, and the <b>presenter's address</b>, "
        "which carries a secret: keep it to yourself.</li>"
        "<li>Open the presenter's address in the browser you project. It signs that browser in and "
        "moves to <code>/classroom/presenter/</code>, so the projected address bar never shows the "
        "secret. The page shows the students' address and QR code above your lab.</li>"
        "<li>Drive the lab: the exercise, every slider and play / pause / time / speed are mirrored "
        "to every student's tab.</li></ol>"
        "<h2>The students</h2><ol>"
        "<li>Open the students' address (<code>/classroom/</code>) or scan the QR code.</li>"
        "<li><b>Follow the presenter</b> shows what the presenter shows; <b>Explore on my own</b> "
        "gives an own lab starting from the presenter's values, and back.</li></ol>"
        "<h2>Good to know</h2><ul>"
        "<li>On a shared Wi-Fi, serve HTTPS (<code>--certfile</code>, <code>--keyfile</code>) so the "
        "secret and its cookie do not travel in clear text.</li>"
        "<li>Connections are capped (<code>--max-connections</code>, 200 by default); past the cap a "
        "student reads that the room is full.</li>"
        "<li>Without a classroom, every lab is also on <a href='/'>the exam page</a> and "
        "<a href='/robots/'>the robots' pages</a>.</li></ul>",
    )
