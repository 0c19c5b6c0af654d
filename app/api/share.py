"""POST /api/robots/share: a robot's shareable link (the description itself, compressed into the URL)."""

from fastapi import APIRouter
from pydantic import BaseModel, Field

from app.api.robots import RobotIn, description_of
from app.errors import RequestError
from app.robots import DescriptionError, share

router = APIRouter(tags=["robots"])


class ShareOut(BaseModel):
    d: str = Field(description="the description as a URL token (compact JSON, zlib, base64url)")
    page: str = Field(description="the robot's page: /robots/custom?d=<token> (or /robots/<preset>)")
    lab: str = Field(description="the robot's 3D lab: /lab/robot/?d=<token> (or /lab/robot/<preset>/)")
    download: str = Field(description="the description as a JSON file to download")


@router.post("/api/robots/share", response_model=ShareOut, summary="A shareable link to any robot")
async def share_robot(body: RobotIn) -> ShareOut:
    """Validate a robot and give the links that carry it: they need no server state, so they survive restarts."""
    d = await description_of(body.robot)
    try:
        token = share.encode(d)
    except DescriptionError as error:
        raise RequestError(("body", "robot"), error.rule, "description_error") from error
    if isinstance(body.robot, str):
        name = body.robot
        return ShareOut(
            d=token,
            page=f"/robots/{name}",
            lab=f"/lab/robot/{name}/",
            download=f"/robots/{name}/description.json",
        )
    return ShareOut(
        d=token,
        page=f"/robots/custom?d={token}",
        lab=f"/lab/robot/?d={token}",
        download=f"/robots/custom/description.json?d={token}",
    )
