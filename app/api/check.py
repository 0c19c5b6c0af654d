"""POST /api/check and GET /api/check/quantities (filled in by the answer-checker issue)."""

from fastapi import APIRouter

router = APIRouter(tags=["check"])
