"""The lab's HTTP and websocket routes under /lab/ (placeholder)."""

from fastapi import APIRouter

router = APIRouter()
