"""requirements.lock: every dependency pyproject.toml names is pinned there, and installs use it."""

import re
import tomllib

from app import ROOT

LOCK = ROOT / "requirements.lock"


def normalized(name: str) -> str:
    """A distribution's name as PyPI compares them (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def pinned() -> dict[str, str]:
    found = re.findall(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;]+)", LOCK.read_text(), re.MULTILINE)
    return {normalized(name): version for name, version in found}


def test_every_dependency_of_pyproject_is_pinned_in_the_lock():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = [
        *project["dependencies"],
        *(r for extra in project["optional-dependencies"].values() for r in extra),
    ]
    names = {normalized(re.match(r"[A-Za-z0-9][A-Za-z0-9._-]*", r).group(0)) for r in wanted}
    missing = names - set(pinned())
    assert not missing, f"`make lock` after changing pyproject.toml: {sorted(missing)} not pinned"


def test_every_install_of_the_makefile_and_the_dockerfile_takes_the_lock():
    makefile = (ROOT / "Makefile").read_text()
    # the project's installs (pip upgrading itself in a new venv is no dependency of the project)
    installs = [line for line in makefile.splitlines() if "pip install" in line and " -e " in line]
    assert installs and all("-c requirements.lock" in line for line in installs), installs
    dockerfile = (ROOT / "Dockerfile").read_text()
    assert "pip install --no-cache-dir -c requirements.lock" in dockerfile
    assert re.search(r"^COPY [^\n]*requirements\.lock", dockerfile, re.MULTILINE)
