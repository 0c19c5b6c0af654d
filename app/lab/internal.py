"""The internal Viser servers answer only this process's own relays, never another local program.

Every Viser server of the lab (and of classroom mode) listens on 127.0.0.1, where any local process,
or a page in a local browser scanning localhost, could open a websocket to it directly and bypass
the secret, the connection cap and the message budget. So each process draws a random token at
start-up, its relays send it as a header of the websocket handshake (which no browser page can
set), and a server closes any connection without it before that connection becomes a client. The
same handshake carries the path a relay connected with, which names a robot lab's robot.
"""

import hmac
import secrets
import weakref

import viser

HEADER = "X-Rplab-Internal"
TOKEN = secrets.token_urlsafe(32)  # per process: each worker has its own servers and relays
REFUSED = "internal lab port: connect through rplab's own address"

# Per server: the ids of connections it refused (a refused one must never become a lab session).
_refused: "weakref.WeakKeyDictionary[viser.ViserServer, set[int]]" = weakref.WeakKeyDictionary()


def headers() -> dict[str, str]:
    """The handshake header that admits a relay to an internal server."""
    return {HEADER: TOKEN}


def _carries_token(connection) -> bool:
    request = getattr(connection, "request", None)
    given = request.headers.get(HEADER, "") if request is not None else ""
    return hmac.compare_digest(given.encode("utf-8", "surrogatepass"), TOKEN.encode())


def guard(server: viser.ViserServer) -> viser.ViserServer:
    """Make `server` close, at once, every connection whose handshake lacks this process's token."""
    websock = server._websock_server  # Viser's websocket layer: the only place the handshake is seen
    refused = _refused.setdefault(server, set())

    @websock.on_client_connect
    async def _check(conn) -> None:
        # Runs on Viser's loop right after the handshake, before Viser reads a single message.
        connection = websock._live_connections.get(conn.client_id)
        if connection is not None and _carries_token(connection):
            return
        refused.add(conn.client_id)
        if connection is not None:
            await connection.close(code=1008, reason=REFUSED)

    @websock.on_client_disconnect
    async def _forget(conn) -> None:
        refused.discard(conn.client_id)

    return server


def admitted(server: viser.ViserServer, client_id: int) -> bool:
    """False for a connection that `guard` refused (checked again where a session would be built)."""
    return client_id not in _refused.get(server, ())


def connection_path(server: viser.ViserServer, client_id: int) -> str | None:
    """The websocket path a client of `server` connected with (None once it has left).

    Viser keeps the handshake only in its websocket layer (where `guard` reads the relay's header);
    there is no public accessor in Viser 1.1.
    """
    connections = getattr(server._websock_server, "_live_connections", {})
    connection = connections.get(client_id)
    request = getattr(connection, "request", None)
    return None if request is None else request.path.partition("?")[0]
