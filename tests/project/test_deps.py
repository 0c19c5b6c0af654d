"""`make deps` (tools/deps.sh): what it does with everything present, and without root, npm or tools.

Nothing is installed or removed here: the missing-program cases run the script as `nobody` (no
apt-get) with a PATH that lacks the programs, in an empty folder (so no axe-core either).
"""

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from app import ROOT

SCRIPT = ROOT / "tools" / "deps.sh"
SETPRIV = shutil.which("setpriv")
PROGRAMS = ("redis-server", "caddy", "maxima")


def make_n(target: str) -> list[str]:
    # Run from inside `make test`, the outer make's level and flags would make this one print
    # "Entering directory" lines around the commands.
    env = {k: v for k, v in os.environ.items() if k not in ("MAKELEVEL", "MAKEFLAGS", "MFLAGS")}
    out = subprocess.run(
        ["make", "--no-print-directory", "-n", target],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.splitlines()


def test_make_test_runs_deps_first_and_deps_runs_the_script():
    assert make_n("deps") == ["sh tools/deps.sh"]
    lines = make_n("test")
    assert lines.index("sh tools/deps.sh") < next(i for i, line in enumerate(lines) if "pytest" in line)


def test_with_everything_present_it_says_so_in_one_line():
    absent = [p for p in PROGRAMS if shutil.which(p) is None]
    absent += [] if Path("/usr/bin/chromium").exists() else ["chromium"]
    absent += [] if (ROOT / "node_modules/axe-core/axe.min.js").exists() else ["axe-core"]
    if absent:
        pytest.skip(
            f"{', '.join(absent)} missing on this machine: `make deps` would install, not say 'nothing to do'"
        )
    out = subprocess.run(["sh", str(SCRIPT)], cwd=ROOT, capture_output=True, text=True, timeout=30)
    assert out.returncode == 0 and out.stderr == ""
    assert out.stdout.splitlines() == [
        "deps: chromium, redis-server, caddy, maxima and axe-core are all here: nothing to do"
    ]


def as_nobody_without_programs(env: dict) -> subprocess.CompletedProcess:
    """The script as `nobody`, PATH holding only `id`, in an empty world-readable folder."""
    if os.geteuid() != 0 or SETPRIV is None:
        pytest.skip("needs root and setpriv to run the script as another user")
    folder = Path(tempfile.mkdtemp(prefix="rplab-deps-"))
    try:
        folder.chmod(0o755)
        (folder / "bin").mkdir(mode=0o755)
        (folder / "bin" / "id").symlink_to(shutil.which("id"))
        command = [SETPRIV, "--reuid=nobody", "--regid=nogroup", "--clear-groups", "env", "-i"]
        command += [f"PATH={folder / 'bin'}", *(f"{k}={v}" for k, v in env.items()), "/bin/sh", str(SCRIPT)]
        return subprocess.run(command, cwd=folder, capture_output=True, text=True, timeout=30)
    finally:
        shutil.rmtree(folder)


def test_not_root_and_no_npm_one_line_per_missing_program_with_how_to_get_it():
    out = as_nobody_without_programs({})
    assert out.returncode == 0, out.stdout + out.stderr  # outside CI a missing program is no error
    lines = out.stdout.splitlines()
    assert not any("installing" in line for line in lines)  # no root, no npm: nothing attempted
    for name in PROGRAMS:
        (line,) = [line for line in lines if line.startswith(f"deps: {name} missing")]
        assert "skipped" in line and f"apt-get install -y {name}" in line
    (axe,) = [line for line in lines if line.startswith("deps: axe-core missing")]
    assert "install npm" in axe and "npm install --no-save axe-core@4.14.1" in axe
    assert len(lines) == len(PROGRAMS) + 1 + (0 if Path("/usr/bin/chromium").exists() else 1)


def test_under_ci_a_missing_program_is_an_error():
    out = as_nobody_without_programs({"CI": "true"})
    assert out.returncode == 1
    assert (
        out.stdout.splitlines()[-1] == "deps: CI must run every test, so a missing program is an error here"
    )
