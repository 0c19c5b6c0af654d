"""The `rplab` command line: `rplab serve [--host 127.0.0.1] [--port 8000] [--classroom]`."""

import argparse
import sys
import threading

from app.settings import FORWARD_RATE, MAX_CONNECTIONS, Settings


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="rplab", description="The RP robot teaching lab.")
    sub = parser.add_subparsers(dest="command", required=True)
    serve = sub.add_parser("serve", help="start the web server (exam page, JSON API, 3D lab)")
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
    args = parser.parse_args(argv)
    if args.command == "serve":
        if args.max_connections < 1:
            parser.error("--max-connections must be at least 1")
        if args.classroom and args.no_lab:
            parser.error("--classroom needs the 3D lab: drop --no-lab")
        if not args.max_messages_per_second > 0:
            parser.error("--max-messages-per-second must be positive")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.command == "serve":
        return serve(args)
    return 2


def serve(args: argparse.Namespace) -> int:
    import uvicorn

    from app import cache
    from app.classroom import access
    from app.main import create_app
    from app.warmup import warm_up

    print("rplab: deriving the model from the Lagrangian ...", end=" ", flush=True)
    seconds = warm_up()
    source = f" (loaded from {cache.cache_dir()})" if cache.loaded else ""
    print(f"done in {seconds:.2f} s{source}", flush=True)

    host = access.bind_host(args.host, args.classroom)
    base = f"http://{access.url_host(host)}:{args.port}"
    secret = access.new_secret() if args.classroom else ""
    settings = Settings(
        host=host,
        port=args.port,
        lab=not args.no_lab,
        cors_origins=tuple(args.cors_origin),
        classroom=args.classroom,
        classroom_secret=secret,
        public_url=base if args.classroom else "",
        max_connections=args.max_connections,
        message_rate=args.max_messages_per_second,
    )
    if args.classroom:
        print_classroom(base, secret)
    else:
        print(f"rplab: open {base}/ in a browser", flush=True)
    # Start an answer-checking worker soon after start-up, so the first check is not a cold start.
    from app.check.pool import warm_in_background

    timer = threading.Timer(1.0, warm_in_background)
    timer.daemon = True
    timer.start()
    # log_level="warning": no access log, so the presenter's URL is never written to a log.
    uvicorn.run(create_app(settings), host=host, port=args.port, log_level="warning")
    return 0


def print_classroom(base: str, secret: str) -> None:
    """The two addresses of classroom mode and the students' one as a QR code, on the terminal only."""
    from app.classroom import access

    students = access.students_url(base)
    print(f"rplab: classroom mode. Students open  {students}", flush=True)
    print(access.qr_terminal(students), flush=True)
    print(f"rplab: presenter (keep it to yourself): {access.presenter_url(base, secret)}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
