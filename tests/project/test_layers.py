"""The layers contract of `make lint` ([tool.importlinter] in pyproject.toml): kept by the app as it
is, broken by one import that runs the wrong way or by a module given no layer.

Each bad import (or new module) goes into a copy of app/ in a temporary folder, never into the
working tree, and `lint-imports` reads that copy: the report must name the contract it breaks.
"""

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LINT = Path(sys.executable).parent / "lint-imports"
FLOW = "One direction of flow: each layer imports only the layers below it"
ENGINE = "The engine below its exercise types"
CIRCLE = "No import circle between the modules or packages of any package"
CONTRACTS = (FLOW, ENGINE, CIRCLE)


def lint(tree: Path) -> subprocess.CompletedProcess:
    """`lint-imports` as `make lint` runs it, on the package `app` found in `tree`."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    return subprocess.run(
        [str(LINT), "--no-cache"], cwd=tree, env=env, capture_output=True, text=True, timeout=120
    )


def verdicts(output: str) -> dict[str, str]:
    """Each contract's verdict (KEPT or BROKEN) from the report's summary lines."""
    found = {}
    for line in output.splitlines():
        for name in CONTRACTS:
            if line.startswith(name + " "):
                found[name] = line[len(name) + 1 :].split()[0]
    return found


@pytest.fixture(scope="module")
def copy_of_app(tmp_path_factory) -> Path:
    """app/ and pyproject.toml copied to a temporary folder, to be spoiled one import at a time."""
    tree = tmp_path_factory.mktemp("layers")
    shutil.copytree(ROOT / "app", tree / "app", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tree / "pyproject.toml")
    return tree


def test_the_app_keeps_every_contract():
    result = lint(ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
    assert verdicts(result.stdout) == dict.fromkeys(CONTRACTS, "KEPT"), result.stdout


def test_the_flow_contract_excuses_no_import():
    """No import is let through the layers: adapters share what they need from a lower layer instead."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    (flow,) = [c for c in config["tool"]["importlinter"]["contracts"] if c["name"] == FLOW]
    assert flow.get("ignored_imports", []) == []


def test_the_copy_keeps_them_too(copy_of_app):
    """The copy is read, not the installed app: unspoiled, it keeps every contract as the app does."""
    result = lint(copy_of_app)
    assert result.returncode == 0, result.stdout + result.stderr
    assert verdicts(result.stdout) == dict.fromkeys(CONTRACTS, "KEPT"), result.stdout


BAD_IMPORTS = {
    # the engine asking an adapter
    "engine -> adapter": ("robots/units.py", "app.api.robots", FLOW),
    # the grammar, a leaf, asking the checker above it
    "grammar -> checker": ("grammar/dimensions.py", "app.check", FLOW),
    # the exam's solvers asking the checker
    "exam stack -> checker": ("exercises/ex1.py", "app.check.feedback", FLOW),
    # one adapter asking another (the lab asking the exam pages)
    "adapter -> adapter": ("lab/limits.py", "app.page.exam_pages", FLOW),
    # the exam page asking the lab again for what both now take from a service (the lab page's version)
    "page -> lab": ("page/worked.py", "app.lab.client", FLOW),
    # the classroom, inside the lab, is held to the lab's layer: it may not ask a page either
    "classroom -> page": ("lab/classroom/pages.py", "app.page.exam_pages", FLOW),
    # the lab asking the classroom that is built on it
    "lab -> its classroom": ("lab/session.py", "app.lab.classroom.room", CIRCLE),
    # the variants, which the API and the pages serve, asking a page
    "variants -> adapter": ("variants/hint.py", "app.page.variants", FLOW),
    # a service asking an adapter (what moved out of the API importing it again)
    "service -> adapter": ("services/models.py", "app.api.errors", FLOW),
    # the engine's core asking one of its exercise types
    "engine core -> exercise type": ("robots/skeleton.py", "app.robots.exercises.profiles", ENGINE),
    # the circle there was: a description's module asking the dynamics that read descriptions
    "circle": ("robots/description.py", "app.robots.newton_euler", CIRCLE),
}


@pytest.mark.parametrize("case", BAD_IMPORTS)
def test_one_import_the_wrong_way_breaks_its_contract(copy_of_app, case):
    module, imported, contract = BAD_IMPORTS[case]
    path = copy_of_app / "app" / module
    original = path.read_text(encoding="utf-8")
    try:
        path.write_text(original + f"\nimport {imported}  # the wrong way\n", encoding="utf-8")
        result = lint(copy_of_app)
    finally:
        path.write_text(original, encoding="utf-8")
    assert result.returncode != 0, result.stdout
    assert verdicts(result.stdout)[contract] == "BROKEN", result.stdout
    importer = "app." + module.removesuffix(".py").replace("/", ".")
    assert importer.rsplit(".", 1)[-1] in result.stdout, result.stdout


@pytest.mark.parametrize(
    ("module", "contract"), [("unplaced.py", FLOW), ("robots/unplaced.py", ENGINE)], ids=["app", "engine"]
)
def test_a_new_module_given_no_layer_breaks_its_contract(copy_of_app, module, contract):
    """Both layer contracts are exhaustive: a module must be placed before it is merged."""
    path = copy_of_app / "app" / module
    try:
        path.write_text('"""A module nobody placed."""\n', encoding="utf-8")
        result = lint(copy_of_app)
    finally:
        path.unlink()
    assert result.returncode != 0, result.stdout
    assert verdicts(result.stdout)[contract] == "BROKEN", result.stdout
    assert "unplaced" in result.stdout, result.stdout
