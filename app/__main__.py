"""The `rplab` command line: `rplab serve [--host 127.0.0.1] [--port 8000] [--classroom] [--workers N]`,
`rplab export moodle --template ex1 --seeds 1-200 -o quiz.xml`, `rplab export prairielearn -o questions/`, `rplab exam check content/exams/2024-06-12`."""

import argparse
import os
import re
import sys
import threading
from pathlib import Path

from app.settings import (
    FORWARD_RATE,
    MAX_BODY_BYTES,
    MAX_CONNECTIONS,
    MAX_HTTP_CONNECTIONS,
    MAX_PER_ADDRESS,
    Settings,
    settings_to_env,
)

SECRET_ENV = "RPLAB_CLASSROOM_SECRET"  # the presenter's secret shared by every replica of a course
MAX_FILE_MB = 20.0  # per Moodle XML file: a site's upload limit is set by its admin, often 20-100 MB
REDIS_PASSWORD_ENV = "RPLAB_REDIS_PASSWORD"  # Redis' password, out of the command line (ps shows argv)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="rplab", description="The RP robot teaching lab.")
    sub = parser.add_subparsers(dest="command", required=True)
    serve = sub.add_parser(
        "serve", help="start the web server (exam page, JSON API, 3D lab)", epilog=fixed_limits()
    )
    serve.add_argument(
        "--host",
        default=None,
        help="address to bind (default 127.0.0.1; with --classroom, this machine's network address)",
    )
    serve.add_argument("--port", type=int, default=8000, help="port to bind (default 8000)")
    serve.add_argument("--no-lab", action="store_true", help="do not start the 3D lab")
    serve.add_argument(
        "--cors-origin",
        action="append",
        default=[],
        metavar="ORIGIN",
        help="allow this origin to call the API from a browser (repeatable; default: none)",
    )
    serve.add_argument(
        "--classroom",
        action="store_true",
        help="classroom mode: a presenter's URL (with a fresh secret) drives, students follow or explore",
    )
    serve.add_argument(
        "--exam",
        action="store_true",
        help="exam mode: a variant's solutions and the exports need the lecturer's secret (printed at start)",
    )
    serve.add_argument(
        "--max-connections",
        type=int,
        default=MAX_CONNECTIONS,
        metavar="N",
        help=f"lab and classroom connections at a time, the presenter not counted (default {MAX_CONNECTIONS})",
    )
    serve.add_argument(
        "--max-messages-per-second",
        type=float,
        default=FORWARD_RATE,
        metavar="R",
        help=f"incoming messages per second passed on for one connection (default {FORWARD_RATE:g})",
    )
    serve.add_argument(
        "--workers",
        type=int,
        default=1,
        metavar="N",
        help="worker processes on the one port, each with its own labs (default 1)",
    )
    serve.add_argument(
        "--redis",
        default="",
        metavar="URL",
        help="classroom state, student count and connection cap through Redis (e.g. redis://127.0.0.1:6379)",
    )
    serve.add_argument("--certfile", type=Path, help="serve HTTPS with this certificate (PEM)")
    serve.add_argument("--keyfile", type=Path, help="the certificate's private key (PEM)")
    serve.add_argument(
        "--public-url",
        default="",
        metavar="URL",
        help="the address students type, when it is not this server's (behind a reverse proxy)",
    )
    serve.add_argument(
        "--max-connections-per-address",
        type=int,
        default=MAX_PER_ADDRESS,
        metavar="N",
        help=f"lab and classroom connections from one client address (default {MAX_PER_ADDRESS}; 0 = no cap). "
        "A classroom behind NAT shares one address: raise it to the class size there",
    )
    serve.add_argument(
        "--max-body-bytes",
        type=int,
        default=MAX_BODY_BYTES,
        metavar="BYTES",
        help=f"largest request body accepted; larger ones get 413 unread (default {MAX_BODY_BYTES}, 1 MiB)",
    )
    serve.add_argument(
        "--max-http-connections",
        type=int,
        default=MAX_HTTP_CONNECTIONS,
        metavar="N",
        help=f"open connections of every kind at a time; beyond it a new one gets 503 (default {MAX_HTTP_CONNECTIONS})",
    )
    serve.add_argument(
        "--cache-max-mb",
        type=float,
        default=None,
        metavar="MB",
        help="size cap of the derivation cache folder; least recently used results go first "
        "(default: $RPLAB_CACHE_MAX_MB, else 100 MB)",
    )
    add_export(sub)
    exam = sub.add_parser("exam", help="exams as content: check a folder of content/exams/")
    exam_sub = exam.add_subparsers(dest="exam_command", required=True)
    exam_check = exam_sub.add_parser("check", help="name the file, line and field of every mistake")
    exam_check.add_argument("folder", help="an exam folder, e.g. content/exams/2024-06-12")
    args = parser.parse_args(argv)
    if args.command == "serve":
        check_scale_out(parser, args)
        if args.max_connections_per_address < 0:
            parser.error("--max-connections-per-address must be 0 (no cap) or more")
        if args.max_body_bytes < 1024:
            parser.error("--max-body-bytes must be at least 1024")
        if args.max_http_connections < 16:
            parser.error("--max-http-connections must be at least 16")
        if args.max_connections < 1:
            parser.error("--max-connections must be at least 1")
        if args.classroom and args.no_lab:
            parser.error("--classroom needs the 3D lab: drop --no-lab")
        if not args.max_messages_per_second > 0:
            parser.error("--max-messages-per-second must be positive")
        if args.cache_max_mb is not None and not args.cache_max_mb > 0:
            parser.error("--cache-max-mb must be positive")
    return args


def fixed_limits() -> str:
    """The server's limits against slow and oversized requests, for `rplab serve --help`."""
    from app import server

    return (
        f"Fixed limits against slow or oversized requests: a request's headers must arrive within "
        f"{server.HEADER_TIMEOUT:g} s and take at most {server.MAX_HEADER_BYTES // 1024} kB (beyond: 431), "
        f"all connections' unfinished headers at most {server.MAX_PENDING_HEADER_BYTES // 2**20} MiB "
        f"(beyond: 503); a body must arrive within {server.BODY_TIMEOUT:g} s, and after its first "
        f"{server.BODY_GRACE:g} s at {server.MIN_BODY_RATE} bytes/s or more on average (slower: 408). "
        "At --max-http-connections, a new connection first closes the one that has waited longest "
        "for its client (for headers or a body)."
    )


def check_scale_out(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Refuse combinations of --workers, --redis, --classroom and TLS files that cannot work."""
    if args.workers < 1:
        parser.error("--workers must be at least 1")
    if args.classroom and args.workers > 1 and not args.redis:
        parser.error(
            "--classroom --workers N needs --redis URL: the presenter's tab lives in one worker and the "
            "followers in every worker, so only Redis can carry the shared session between them"
        )
    if args.redis and not args.classroom:
        parser.error("--redis carries classroom mode's shared session: add --classroom")
    if args.redis and not args.redis.startswith(("redis://", "rediss://", "unix://")):
        parser.error("--redis must be a URL such as redis://127.0.0.1:6379")
    if (args.certfile is None) != (args.keyfile is None):
        parser.error("HTTPS needs both --certfile and --keyfile")
    shared = os.environ.get(SECRET_ENV)
    if (
        (args.classroom or args.exam)
        and shared is not None
        and not re.fullmatch(r"[A-Za-z0-9_-]{22,}", shared)
    ):
        parser.error(f"{SECRET_ENV} must be at least 22 URL-safe characters (e.g. secrets.token_urlsafe(24))")
    for path in (args.certfile, args.keyfile):
        if path is not None and not path.is_file():
            parser.error(f"no such file: {path}")


def add_export(sub) -> None:
    """`rplab export moodle|prairielearn`: exam variants as files an LMS imports."""
    export = sub.add_parser("export", help="export exam variants: Moodle XML (STACK) or PrairieLearn folders")
    export.add_argument("format", choices=["moodle", "prairielearn"])
    export.add_argument("--template", action="append", default=[], help="ex1..ex5 (repeatable; default: all)")
    export.add_argument("--seeds", default="1-200", help="seeds, e.g. 1-200 or 1,5,9-12 (default 1-200)")
    export.add_argument(
        "--qtype",
        action="append",
        choices=["stack", "formulas"],
        default=[],
        help="moodle: STACK questions, Formulas questions for the numbers (T*, the holding torques; "
        "needs the qtype_formulas plugin); repeatable, default both",
    )
    export.add_argument(
        "--max-file-mb",
        type=float,
        default=MAX_FILE_MB,
        metavar="N",
        help=f"moodle: split into whole quizzes of at most N MB each, name-01.xml, name-02.xml, ... "
        f"(default {MAX_FILE_MB:g}, under Moodle's usual upload limits; at least 0.1)",
    )
    export.add_argument(
        "-o", "--output", required=True, help="the XML file (moodle) or a folder (prairielearn)"
    )


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.command == "serve":
        return serve(args)
    if args.command == "export":
        from app.variants.export import run

        return run(args)
    if args.command == "exam":
        from app.exams.check import run as check_exam
        from app.page.worked import mistakes as page_check

        return check_exam(args.folder, route_check, page_check)
    return 2


def route_check(kind: str, body: dict) -> None:
    """An exam exercise of a type its route solves (redundancy), sent to that route in this process:
    its refusal, if any, as the field and rule the route names."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    from pydantic import ValidationError

    from app.api.redundancy import RedundancyIn, redundancy
    from app.errors import RequestError
    from app.robots.exercises.typed import Unsolvable
    from app.robots.field_error import FieldError

    if kind != "redundancy":
        raise ValueError(f"no route check for {kind!r}")
    try:
        request = RedundancyIn.model_validate(body)
    except ValidationError as error:
        first = error.errors()[0]
        raise FieldError(_field(first["loc"]), first["msg"]) from None
    try:
        # In a thread of its own: the caller may be inside a running event loop (a test run, a notebook),
        # where asyncio.run refuses to start.
        with ThreadPoolExecutor(1) as thread:
            thread.submit(asyncio.run, redundancy(request)).result()
    except RequestError as error:
        loc = tuple(p for p in error.loc if p != "body")
        if error.kind in ("singular", "no_solution") or not loc:
            raise Unsolvable(error.msg) from None
        raise FieldError(_field(loc), error.msg) from None


def _field(loc) -> str:
    """A route's error location as a field path: ("tasks", 0, "target") -> tasks[0].target."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def serve(args: argparse.Namespace) -> int:
    import uvicorn

    from app import cache, server, starting
    from app.services import access

    if args.cache_max_mb is not None:  # through the environment, so every worker process keeps it
        os.environ[cache.MAX_MB_ENV] = f"{args.cache_max_mb:g}"

    host = access.bind_host(args.host, args.classroom)
    scheme = "https" if args.certfile else "http"
    base = args.public_url.rstrip("/") or f"{scheme}://{access.url_host(host)}:{args.port}"
    # Replicas of one course (many machines) share the presenter's secret through the environment.
    secret = (os.environ.get(SECRET_ENV) or access.new_secret()) if args.classroom or args.exam else ""
    settings = Settings(
        host=host,
        port=args.port,
        lab=not args.no_lab,
        cors_origins=tuple(args.cors_origin),
        classroom=args.classroom,
        exam=args.exam,
        classroom_secret=secret,
        public_url=base if args.classroom else "",
        redis_url=args.redis,
        redis_password=os.environ.get(REDIS_PASSWORD_ENV, ""),
        max_connections=args.max_connections,
        message_rate=args.max_messages_per_second,
        max_per_address=args.max_connections_per_address,
        max_body_bytes=args.max_body_bytes,
        max_http_connections=args.max_http_connections,
    )
    if args.classroom:
        print_classroom(base, secret)
    if args.exam:
        print(f"rplab: exam mode. The lecturer (keep it to yourself): {base}/lecturer/{secret}/", flush=True)
    # Said only once a request is answered: before that a browser would get "connection refused".
    announce_when_answering(host, args.port, bool(args.certfile), f"rplab: open {base}/ in a browser")
    # No access log, so the presenter's URL is never written to a log; a header deadline, a
    # connection cap and a rate-limited log against slow or flooding clients (app.server).
    options: dict = {"host": host, "port": args.port, **server.options(settings.max_http_connections)}
    if args.certfile:
        options.update(ssl_certfile=str(args.certfile), ssl_keyfile=str(args.keyfile))
    if args.workers == 1:
        starting.report_warm_up()
        starting.warm_pools_after_warm_up()
        uvicorn.run(starting.serving(settings), **options)
        return 0
    print(f"rplab: {args.workers} worker processes on port {args.port}", flush=True)
    settings_to_env(settings)
    fork_workers()
    uvicorn.run("app.starting:worker_app", factory=True, workers=args.workers, **options)
    return 0


def announce_when_answering(host: str, port: int, tls: bool, line: str, timeout: float = 600.0) -> None:
    """Print `line` from a background thread once GET / on host:port answers 200: the page a browser
    opens, which waits for the warm-up (the health check answers before it)."""
    import http.client
    import ssl
    import time

    target = {"0.0.0.0": "127.0.0.1", "::": "::1", "": "127.0.0.1"}.get(host, host)
    context = None
    if tls:  # this server's own certificate, whatever name it carries: only "does it answer" matters
        context = ssl.create_default_context()
        context.check_hostname, context.verify_mode = False, ssl.CERT_NONE

    def answers() -> bool:
        connection = (
            http.client.HTTPSConnection(target, port, timeout=2.0, context=context)
            if tls
            else http.client.HTTPConnection(target, port, timeout=2.0)
        )
        try:
            connection.request("GET", "/")
            return connection.getresponse().status == 200
        except (OSError, http.client.HTTPException):
            return False
        finally:
            connection.close()

    def watch() -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if answers():
                print(line, flush=True)
                return
            time.sleep(0.02)

    # Once here first (refused: nothing listens yet), so every lazy import and codec the request
    # needs is loaded before the thread starts: `--workers` forks while it runs, and a child forked
    # while this thread held an import lock would wait for it forever.
    answers()
    threading.Thread(target=watch, name="rplab-announce", daemon=True).start()


def fork_workers() -> None:
    """Let uvicorn's supervisor fork its workers from this process instead of spawning fresh ones.

    uvicorn's worker model serves: the workers share one listening socket, uvicorn restarts one that
    dies, and they run with the very uvicorn options of a single process. Forked rather than
    spawned, a worker starts without a fresh interpreter; each then builds its app and warms up on
    its own, after the port answers (app.starting). The app's modules are not imported here first:
    on two cores the workers import in parallel, and the port answers a second and a half sooner.
    """
    import multiprocessing

    import uvicorn._subprocess

    uvicorn._subprocess.spawn = multiprocessing.get_context("fork")


def print_classroom(base: str, secret: str) -> None:
    """The two addresses of classroom mode and the students' one as a QR code, on the terminal only."""
    from app.services import access

    students = access.students_url(base)
    print(f"rplab: classroom mode. Students open  {students}", flush=True)
    print(access.qr_terminal(students), flush=True)
    print(f"rplab: presenter (keep it to yourself): {access.presenter_url(base, secret)}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
