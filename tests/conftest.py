"""Shared fixtures: free ports, a real rplab server process, a real Chromium."""

import contextlib
import itertools
import os
import re
import shutil
import socket
import ssl
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from app import ROOT

ARTIFACTS = ROOT / "test-artifacts"
# axe-core from the npm registry (`make deps` installs it); never served by the app.
AXE = ROOT / "node_modules" / "axe-core" / "axe.min.js"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--enable-unsafe-swiftshader",
]


def free_port() -> int:
    """An ephemeral port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class LiveServer:
    """A real `rplab serve` process on a free port; stopped by its pid.

    Ready once it answers /api/health and (unless `warm=False`) every one of its processes has said
    it warmed up: the port answers before the model is derived and the page rendered.
    """

    def __init__(
        self,
        *extra_args: str,
        lab: bool = True,
        ca: Path | None = None,
        env: dict | None = None,
        prefix: tuple[str, ...] = (),
        warm: bool = True,
    ):
        self.ca = ca  # the certificate to trust when the server speaks HTTPS (--certfile)
        workers = int(extra_args[extra_args.index("--workers") + 1]) if "--workers" in extra_args else 1
        self.warm_lines = workers if warm else 0
        ARTIFACTS.mkdir(exist_ok=True)
        # A port free a moment ago can be taken before the server binds it (another server's
        # ephemeral Viser port, CI saw it): then the server is started again on another one.
        for attempt in range(3):
            self.port = free_port()
            self.url = f"{'https' if ca else 'http'}://127.0.0.1:{self.port}"
            self.log_path = ARTIFACTS / f"server-{self.port}.log"
            args = [*prefix, *self.command(), "--port", str(self.port), *extra_args]  # prefix: e.g. taskset
            if not lab:
                args.append("--no-lab")
            self._log = open(self.log_path, "w")  # noqa: SIM115 - the server's stdout while it runs; stop() closes it
            self.process = subprocess.Popen(
                args, cwd=ROOT, stdout=self._log, stderr=subprocess.STDOUT, env={**os.environ, **(env or {})}
            )
            try:
                self._wait_ready()
                return
            except RuntimeError:
                if attempt == 2 or "address already in use" not in self.log():
                    raise
                self._log.close()

    def _wait_ready(self, timeout: float = 240.0) -> None:
        deadline = time.monotonic() + timeout
        answered = False
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"rplab exited early:\n{self.log()}")
            with contextlib.suppress(httpx.HTTPError):
                answered = answered or self.get("/api/health", timeout=1.0).status_code == 200
            if answered and self.log().count("warmed up in ") >= self.warm_lines:
                return
            time.sleep(0.1)
        self.stop()
        raise RuntimeError(f"rplab did not answer within {timeout} s:\n{self.log()}")

    @staticmethod
    def command() -> list[str]:
        return [sys.executable, "-m", "app", "serve"]

    def get(self, path: str, **kwargs) -> httpx.Response:
        """GET a path of this server (trusting its own certificate over HTTPS); 30 s to answer unless
        told (httpx's 5 s is less than a starved machine needs)."""
        kwargs.setdefault("timeout", 30.0)
        return httpx.get(self.url + path, verify=self.ssl_context() or True, **kwargs)

    def ssl_context(self) -> ssl.SSLContext | None:
        """A client context that trusts this server's own certificate (None over plain HTTP)."""
        return ssl.create_default_context(cafile=str(self.ca)) if self.ca else None

    def log(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text()

    def mark(self) -> None:
        """Start of a test on this server: `new_log()` is what the server wrote since."""
        self._mark = len(self.log())

    def new_log(self) -> str:
        """What the server wrote since `mark()` (the whole log if never marked): on a server the session
        shares, one test's traceback is that test's failure, not every later test's too."""
        return self.log()[getattr(self, "_mark", 0) :]

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._log.close()


@pytest.fixture(scope="module")
def client():
    """The app in this process without its lab (FastAPI's TestClient), one per test module."""
    from fastapi.testclient import (
        TestClient,  # the app is imported by the tests that use it, not by every run
    )

    from app.main import create_app
    from app.settings import Settings

    with TestClient(create_app(Settings(lab=False))) as c:
        yield c


@pytest.fixture(scope="session")
def _shared_server():
    server = LiveServer()
    yield server
    server.stop()


@pytest.fixture
def live_server(_shared_server):
    """One real rplab process (with the lab) shared by the tests that need it, marked at each test's
    start (LiveServer.new_log)."""
    _shared_server.mark()
    return _shared_server


def missing(reason: str) -> None:
    """A program a test drives is not on this machine: skip, naming it, or fail under CI=true
    (where every test must run)."""
    if os.environ.get("CI") == "true":
        pytest.fail(f"every test must run in CI: {reason}")
    pytest.skip(reason)


def program(name: str, needed_for: str) -> str:
    """The path of a Debian program a test drives (`make deps` installs it as root), else `missing`."""
    path = shutil.which(name) or (f"/usr/bin/{name}" if os.access(f"/usr/bin/{name}", os.X_OK) else None)
    if path is None:
        missing(
            f"{name} is missing ({needed_for}): `make deps` as root installs it, or apt-get install -y {name}"
        )
    return path


def _browser_missing_reason() -> str | None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright for Python is not installed (pip install playwright)"
    if not CHROMIUM.exists():
        return "Debian's Chromium is missing: `make deps` as root installs it, or apt-get install -y chromium"
    return None


# Headless Chromium draws Viser's 3D scene in software (SwiftShader) at 60 frames/s in every open tab:
# that, not the test, was most of a browser test's CPU. A test that does not measure frames gets them
# at a few per second: every callback asked for is still called, in order, with the frame's time, only
# later (a message Viser applies in its next frame comes up to one period late; tests wait on events).
FRAMES_PER_SECOND = 3
THROTTLED_FRAMES = f"""(() => {{
  const period = 1000 / {FRAMES_PER_SECOND};
  const frame = window.requestAnimationFrame.bind(window);
  let callbacks = new Map(), nextId = 1, pending = false, last = -Infinity;
  const draw = (time) => {{
    pending = false;
    last = time;
    const due = callbacks;
    callbacks = new Map();
    for (const callback of due.values()) {{
      try {{ callback(time); }} catch (error) {{ setTimeout(() => {{ throw error; }}); }}
    }}
  }};
  window.requestAnimationFrame = (callback) => {{
    callbacks.set(nextId, callback);
    if (!pending) {{
      pending = true;
      setTimeout(() => frame(draw), Math.max(0, last + period - performance.now()));
    }}
    return nextId++;
  }};
  window.cancelAnimationFrame = (id) => {{ callbacks.delete(id); }};
}})();"""


# The keyword arguments of a page or context whose labs need not move: lab.js starts a lab paused
# when the system asks for reduced motion. A test that checks layout, readouts or accessibility, not the
# animation, opens its pages so: a playing lab cost its tab, Chromium's GPU process and the server's
# 30 Hz ticker 0.35 s of CPU a second against 0.12 s paused (one /lab/ex5/ tab idle at 1280 x 720).
STILL = {"reduced_motion": "reduce"}


# Playwright's own 30 s for a click or a navigation given no timeout: a lab's button took longer to
# appear on a starved machine (load 8-10). A wait ends at its event, so a longer one costs nothing.
ACTION_TIMEOUT_MS = 90_000


class Chromium:
    """Playwright's Browser whose new pages and contexts get THROTTLED_FRAMES unless `real_frames`
    (set for a test marked `frames`, one that measures frames), and ACTION_TIMEOUT_MS."""

    def __init__(self, browser) -> None:
        self._browser = browser
        self.real_frames = False

    def _prepared(self, context):
        context.set_default_timeout(ACTION_TIMEOUT_MS)
        if not self.real_frames:
            context.add_init_script(THROTTLED_FRAMES)
        return context

    def new_context(self, **kwargs):
        return self._prepared(self._browser.new_context(**kwargs))

    def new_page(self, **kwargs):
        page = self._browser.new_page(**kwargs)
        self._prepared(page.context)
        return page

    def __getattr__(self, name: str):
        return getattr(self._browser, name)


@pytest.fixture(scope="session")
def browser():
    """Debian's Chromium driven by Playwright; skips locally if absent, fails under CI=true."""
    reason = _browser_missing_reason()
    if reason:
        missing(reason)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
        yield Chromium(chromium)
        chromium.close()


@pytest.fixture(autouse=True)
def _frames(request):
    """A test marked `frames` measures animation frames: its pages get Chromium's own, 60 per second."""
    if request.node.get_closest_marker("frames") is None:
        yield
        return
    chromium = request.getfixturevalue("browser")
    chromium.real_frames = True
    yield
    chromium.real_frames = False


@pytest.fixture
def artifacts() -> Path:
    """Folder for screenshots and logs that CI keeps."""
    ARTIFACTS.mkdir(exist_ok=True)
    return ARTIFACTS


@pytest.fixture(scope="session")
def axe_source() -> str:
    """axe-core's script, injected into pages by the accessibility tests; skips locally if absent."""
    if not AXE.exists():
        missing(
            "axe-core is missing: `make deps` installs it with npm (npm install --no-save axe-core@4.14.1)"
        )
    return AXE.read_text(encoding="utf-8")


# The suite's tiers, decided from each file (its name, what it starts) so a new file is placed with no
# marker to remember: `-m "not browser and not live and not slow"` is `make check`'s unit tier.
TIERS = ("browser", "live", "slow")
# A file that starts a process: a server (LiveServer, the session's live_server) or another program.
STARTS_A_PROCESS = re.compile(r"\bLiveServer\b|\blive_server\b|\bPopen\(")
# Measured (pytest --durations, the unit tier on this 2-core machine under a load average of ~10):
# the files that start no process whose tests took 15 s or more in all, their sympy derivations,
# property runs and solver sweeps being what costs. `make check` runs the rest.
SLOW_FILES = frozenset(
    {
        "test_api_fuzz.py",  # schemathesis over 38 operations, ~650 cases each: minutes
        "test_robots_oracle.py",  # Kane and energy oracles on every preset and drawn robots: ~290 s
        "test_tracking.py",  # closed loops on drawn robots (each derived): 29 s
        "test_adaptive.py",  # the regressor on drawn robots (each derived), 40 s of adaptation: 20 s
        "test_control_api.py",  # every law and refusal through the route, extreme bodies to their budget: 56 s
        "test_robots_exercises.py",  # 54 s
        "test_schema_rules.py",  # 51 s
        "test_redundancy_api.py",  # 48 s
        "test_interaction.py",  # 48 s: closed loops simulated against walls and surfaces
        "test_interaction_redundant.py",  # 30-45 s: a spatial 4R derived cold, redundant loops against walls
        "test_variants.py",  # 42 s
        "test_robots_newton_euler.py",  # 41 s
        "test_redundancy_kinematics.py",  # 31 s
        "test_robots_one_state.py",  # 29 s
        "test_robots_api.py",  # 24 s
        "test_robots_exercises_numeric.py",  # 23 s
        "test_fair_derivation.py",  # 18 s
        "test_robot_pages.py",  # 16 s
        # Measured 2026-12-21 under a load average of ~10 (the figures are 3-5x a quiet machine's):
        "test_export_size.py",  # 340 s: whole exports written and streamed
        "test_export_stack_random.py",  # 250 s: Maxima with STACK's library, per template
        "test_export_stack_answers.py",  # 90 s: Maxima grading a class's typed answers
        "test_definiteness.py",  # 85 s: exact and sampled proofs of M > 0
        "test_robots_backend.py",  # 75 s: a six-joint robot derived to compare with Pinocchio
        "test_first_compile.py",  # 68 s: a fresh robot compiled while health is asked
        "test_robots_extras_api.py",  # 30 s: the app's derivation and checker workers started cold
        "test_exam_pages.py",  # 35 s: each exam solved once in the workers, cold
        "test_redundancy_answers.py",  # 24 s: redundancy solves and the checker's workers, cold
        "test_residual.py",  # 17 s: closed loops with residuals on five robots, each model compiled
        "test_regulation.py",  # 25 s: closed loops sampled finely enough to integrate V' against V
        "test_elastic.py",  # 36 s: elastic-joint loops to rest on four presets
        "test_regulation_api.py",  # 39 s: the routes, the 2R derived cold in the workers
        "test_underactuated.py",  # 19 s: the route's first call derives the 2R cold in its worker
        "test_gain_condition.py",  # 15-34 s in a fresh process: the checker's judging workers start cold
        "test_compiled_rnea.py",  # 60 s on a fresh machine: numba compiles four robots' Newton-Euler
    }
)


def file_tiers(path: Path) -> frozenset[str]:
    """The tiers every test of a test file belongs to, read from its name and source."""
    tiers = set()
    if path.name.endswith("_browser.py"):
        tiers.add("browser")
    if STARTS_A_PROCESS.search(path.read_text(encoding="utf-8")):
        tiers.add("live")
    if path.name in SLOW_FILES:
        tiers.add("slow")
    return frozenset(tiers)


def deselected_whole(path: Path, expression: str) -> bool:
    """True when `-m expression` leaves out every test of this file: then the file is not even
    imported (collecting a file imports the app and what its tests build at import)."""
    if not expression or not path.name.startswith("test_") or path.suffix != ".py":
        return False
    from _pytest.mark.expression import Expression

    tiers = file_tiers(path)
    # Some of a file's tests may carry a tier the file has not (a browser test among live ones): a
    # tier its source names is unknown, as is every other marker; left out only if no mix matches.
    source = path.read_text(encoding="utf-8")
    unknown = [t for t in TIERS if t not in tiers and re.search(rf"\b{t}\b", source)]
    compiled = Expression.compile(expression)
    for mix in itertools.product((False, True), repeat=len(unknown) + 1):
        present = tiers | {t for t, on in zip(unknown, mix, strict=False) if on}
        if compiled.evaluate(
            lambda name, other=mix[-1], present=present: name in present if name in TIERS else other
        ):
            return False
    return True


def pytest_ignore_collect(collection_path: Path, config) -> bool | None:
    return True if deselected_whole(collection_path, config.getoption("markexpr")) else None


@pytest.hookimpl(tryfirst=True)  # before `-m` deselects by these markers
def pytest_collection_modifyitems(items):
    """Each test gets its file's tiers (browser, live, slow), and a test that opens Chromium is a
    browser test wherever it lives. `make test`'s two xdist workers (--dist loadgroup): every file that
    drives Chromium goes to one worker, one file after another (two software-WebGL browsers at once
    starved each other's labs on two cores); every other file runs whole on either worker, its module
    fixtures set up once, but a file of SPREAD_FILES, whose tests go to either worker one by one."""
    tiers = {path: file_tiers(path) for path in {item.path for item in items}}
    browser_files = {item.path for item in items if "browser" in getattr(item, "fixturenames", ())}
    for item in items:
        for tier in tiers[item.path]:
            item.add_marker(tier)
        if "browser" in getattr(item, "fixturenames", ()):
            item.add_marker("browser")
        if item.path.name not in SPREAD_FILES:
            item.add_marker(
                pytest.mark.xdist_group("chromium" if item.path in browser_files else item.path.name)
            )


# Files whose tests xdist may hand to either worker one by one: each test takes up to a minute and their
# module fixtures cost seconds (the fuzz: 38 operations, ~650 cases each, one schema loaded per worker).
SPREAD_FILES = frozenset({"test_api_fuzz.py"})
