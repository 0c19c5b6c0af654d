"""A lab tab on an in-process Viser server (the `server` fixture of tests/lab): its client, no browser."""

import types

import viser


def client_of(server: viser.ViserServer):
    """What a tab takes for its client: the server's GUI and scene, a camera with no reports yet."""
    return types.SimpleNamespace(
        gui=server.gui, scene=server.scene, camera=types.SimpleNamespace(), flush=server.flush
    )
