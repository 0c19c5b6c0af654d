"""The classroom's two wrapper pages (HTML around one Viser frame) and the "room is full" page."""

import html

HEAD = (
    "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
    "<meta name='viewport' content='width=device-width, initial-scale=1'>"
    "<title>{title}</title><link rel='stylesheet' href='/static/classroom/classroom.css'></head>"
)


def students_page() -> str:
    """Follow (the shared session, read-only) or explore (an own lab from the presenter's values)."""
    return (
        HEAD.format(title="rplab · classroom")
        + "<body class='students'><header><b>RP robot lab · classroom</b>"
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
        HEAD.format(title="rplab · presenter") + "<body class='presenter'><header>"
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
        HEAD.format(title="rplab · the room is full") + "<body class='full'><main><h1>The room is full</h1>"
        f"<p>{limit} people are connected, the most this server accepts. "
        "Please try again in a moment.</p></main></body></html>"
    )
