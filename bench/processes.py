"""Stopping the servers a figure started, so that one slow to stop costs seconds, never the run."""

import os
import signal
import subprocess


def stop(proc: subprocess.Popen, grace: float = 30.0) -> None:
    """SIGTERM, and SIGKILL (to its process group when it leads one: a server's forked workers) after
    `grace` seconds; never raises. A TimeoutExpired here once failed a figure and left its server
    running beside every figure after it."""
    if proc.poll() is None:
        proc.terminate()
    try:
        proc.wait(timeout=grace)
        return
    except subprocess.TimeoutExpired:
        pass
    try:
        if os.getpgid(proc.pid) == proc.pid:
            os.killpg(proc.pid, signal.SIGKILL)
        else:
            proc.kill()
    except ProcessLookupError:
        pass  # it ended meanwhile
    proc.wait()  # SIGKILL cannot be caught: this returns
