"""The Viser 3D lab (placeholder until the lab issue lands)."""

from app.settings import Settings


class Lab:
    """Handle to the running lab; stop() releases it."""

    def stop(self) -> None:
        pass


def start_lab(settings: Settings) -> Lab:
    """Start the lab's Viser server(s)."""
    return Lab()
