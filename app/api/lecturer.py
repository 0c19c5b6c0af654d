"""Exam mode: a variant's answers (solutions, exports) only for the lecturer, who holds the secret.

The lecturer's secret is the classroom's presenter's secret (one secret per course, printed at start-up
or shared by every replica through RPLAB_CLASSROOM_SECRET). A browser trades it once for an HttpOnly,
SameSite=Strict cookie at ``/lecturer/<secret>/`` (the address bar then drops it); a script sends it
as ``Authorization: Bearer <secret>``. Without exam mode (practice) everything stays open.
"""

import html

from fastapi import APIRouter, HTTPException, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app.services import access
from app.services.access import COOKIE, answers_shown, is_lecturer, secret_of
from app.variants import TEMPLATES

router = APIRouter(include_in_schema=False)

PRIVATE = {"Cache-Control": "no-store", "Referrer-Policy": "no-referrer"}
NEEDS_SECRET = (
    "exam mode: a variant's solutions and exports need the lecturer's secret "
    "(Authorization: Bearer <secret>, or the cookie set by /lecturer/<secret>/)"
)


def require_answers(request: Request) -> None:
    """401 naming the rule when exam mode withholds a variant's answers from this request."""
    if not answers_shown(request):
        raise HTTPException(status_code=401, detail=NEEDS_SECRET, headers={"WWW-Authenticate": "Bearer"})


def _page(body: str) -> str:
    return (
        '<!doctype html><html lang="en"><head><meta charset="utf-8"><title>rplab: the lecturer</title>'
        '<link rel="icon" href="data:,"><link rel="stylesheet" href="/static/page.css"></head><body>'
        f'<main id="main" class="exercise">{body}</main></body></html>'
    )


@router.get("/lecturer/{secret}/")
def lecturer_login(secret: str, request: Request) -> Response:
    """Trade the secret for the lecturer's cookie, then show an address without it."""
    if not request.app.state.settings.exam or not access.is_presenter(secret, secret_of(request)):
        return Response(status_code=403)
    response = RedirectResponse("/lecturer/", status_code=303, headers=PRIVATE)
    response.set_cookie(
        COOKIE,
        secret,
        path="/",  # the variant pages and the exports
        httponly=True,
        samesite="strict",
        secure=request.url.scheme == "https",
    )
    return response


@router.get("/lecturer/")
def lecturer_page(request: Request) -> Response:
    """What the lecturer may open in exam mode: the variants with solutions, the exports."""
    if not request.app.state.settings.exam or not is_lecturer(request):
        return Response(status_code=403)
    rows = "".join(
        f"<li>{html.escape(t.title)}: <a href='/variants/{t.name}/1'>variant 1 with its solution</a> · "
        f"<a href='/api/export/moodle?template={t.name}&amp;seeds=1-20'>Moodle XML, seeds 1-20</a> · "
        f"<a href='/api/export/prairielearn?template={t.name}&amp;seeds=1-20'>PrairieLearn zip</a></li>"
        for t in TEMPLATES.values()
    )
    return HTMLResponse(
        _page(
            f"<h1>Exam mode: you are the lecturer</h1><p>Solutions and exports are open to you.</p><ul>{rows}</ul>"
        ),
        headers=PRIVATE,
    )
