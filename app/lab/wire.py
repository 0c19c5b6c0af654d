"""Viser's websocket protocol, the parts every headless client of ours needs (notes/viser.md §3)."""

import viser

# Viser closes a connection whose subprotocol does not name its exact version.
SUBPROTOCOL = f"viser-v{viser.__version__}"

# A tab becomes a Viser client (on_client_connect fires) only after its first camera report.
CAMERA = {
    "type": "ViewerCameraMessage",
    "wxyz": (1.0, 0.0, 0.0, 0.0),
    "position": (0.0, -2.0, 0.5),
    "fov": 0.8,
    "near": 0.01,
    "far": 100.0,
    "image_height": 720,
    "image_width": 1280,
    "look_at": (0.0, 0.0, 0.0),
    "up_direction": (0.0, 0.0, 1.0),
}
