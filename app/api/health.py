"""GET /api/health."""

from fastapi import APIRouter

router = APIRouter(tags=["health"])


@router.get("/api/health")
async def health() -> dict[str, str]:
    """Liveness: {"status": "ok"}, answered on the event loop without waiting for a thread."""
    return {"status": "ok"}
