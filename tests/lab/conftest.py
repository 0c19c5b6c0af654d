"""The lab tests' in-process Viser server, for tabs driven without a browser (tests.lab.in_process)."""

import pytest
import viser


@pytest.fixture(scope="module")
def server():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()
