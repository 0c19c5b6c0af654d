"""The exam page at / (placeholder until the page issue lands)."""

from fastapi import APIRouter
from fastapi.responses import HTMLResponse

router = APIRouter()


@router.get("/", response_class=HTMLResponse, include_in_schema=False)
def index() -> str:
    return (
        "<!doctype html><html lang='en'><head><meta charset='utf-8'><title>rplab</title></head>"
        "<body><h1>rplab</h1><p>Robotics 2, September 19, 2024: the RP robot lab.</p></body></html>"
    )
