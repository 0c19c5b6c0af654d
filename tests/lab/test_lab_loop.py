"""The lab's Viser servers run their thread's loop on uvloop (figure 6: a tab's wake-ups are cheaper)."""

import asyncio

import pytest

from app.lab import quiet_viser_server


def test_a_lab_viser_server_runs_on_uvloop_and_leaves_the_policy_as_it_was():
    uvloop = pytest.importorskip("uvloop")  # a dependency wherever it installs (not on Windows)
    before = asyncio.get_event_loop_policy()
    server = quiet_viser_server()
    try:
        assert isinstance(server._websock_server._background_event_loop, uvloop.Loop)
        assert asyncio.get_event_loop_policy() is before  # nothing else in the process changes loop
    finally:
        server.stop()
