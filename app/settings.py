"""Server settings, chosen on the command line (see app.__main__)."""

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Settings:
    """How one rplab process serves: addresses, the lab, cross-origin access."""

    host: str = "127.0.0.1"
    port: int = 8000
    lab: bool = True  # start the Viser lab in the lifespan
    lab_port: int = 0  # internal Viser port(s); 0 = free ephemeral ports
    cors_origins: tuple[str, ...] = field(default_factory=tuple)
