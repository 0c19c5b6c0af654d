"""GET /api/health."""

from fastapi import APIRouter

router = APIRouter(tags=["health"])


@router.get("/api/health")
def health() -> dict[str, str]:
    """Liveness: {"status": "ok"}."""
    return {"status": "ok"}
