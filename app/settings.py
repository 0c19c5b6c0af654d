"""Server settings, chosen on the command line (see app.__main__)."""

import dataclasses
import json
import os
from dataclasses import dataclass, field

MAX_CONNECTIONS = 200  # lab and classroom websockets at a time
FORWARD_RATE = 60.0  # messages/s a connection may send on to a lab (a dragged slider sends ~60)
MAX_PER_ADDRESS = 40  # lab and classroom websockets from one client address (a NAT shares one)
MAX_BODY_BYTES = 1 << 20  # request body limit: 1 MiB (docs/api.md, "Errors")
MAX_HTTP_CONNECTIONS = 2000  # open connections of every kind, HTTP and websocket (app.server)


@dataclass(frozen=True)
class Settings:
    """How one rplab process serves: addresses, the lab, cross-origin access, classroom mode."""

    host: str = "127.0.0.1"
    port: int = 8000
    lab: bool = True  # start the Viser lab in the lifespan
    lab_port: int = 0  # internal Viser port(s); 0 = free ephemeral ports
    cors_origins: tuple[str, ...] = field(default_factory=tuple)
    classroom: bool = False  # a presenter drives a shared session that students follow (app.lab.classroom)
    exam: bool = False  # a variant's solutions and exports only for the secret's holder (app.api.lecturer)
    # The presenter's (and, in exam mode, the lecturer's) secret: kept out of repr() so it never reaches a log.
    classroom_secret: str = field(default="", repr=False)
    redis_url: str = ""  # classroom state, counts and cap through Redis (many workers); "" = in-process
    redis_password: str = field(default="", repr=False)  # when the URL has none (kept out of argv)
    public_url: str = ""  # base URL students type (the machine address and port); "" = from the request
    max_connections: int = MAX_CONNECTIONS  # lab and classroom websockets at a time (presenter exempt)
    message_rate: float = FORWARD_RATE  # incoming messages/s forwarded per connection
    max_per_address: int = MAX_PER_ADDRESS  # lab and classroom websockets per client address (0: no cap)
    max_body_bytes: int = MAX_BODY_BYTES  # larger request bodies get 413
    max_http_connections: int = MAX_HTTP_CONNECTIONS  # open connections at a time, beyond: 503 and closed


SETTINGS_ENV = "RPLAB_SETTINGS"  # how `rplab serve --workers N` hands its settings to each worker


def settings_to_env(settings: Settings) -> None:
    """Export the settings for the worker processes (read back by settings_from_env)."""
    os.environ[SETTINGS_ENV] = json.dumps(dataclasses.asdict(settings))


def settings_from_env() -> Settings:
    """The settings a worker process was started with."""
    fields = json.loads(os.environ.get(SETTINGS_ENV, "{}"))
    return Settings(**{k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()})
