"""The `rplab` command line: `rplab serve [--host 127.0.0.1] [--port 8000]`."""

import argparse
import sys
import threading

from app.settings import Settings


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="rplab", description="The RP robot teaching lab.")
    sub = parser.add_subparsers(dest="command", required=True)
    serve = sub.add_parser("serve", help="start the web server (exam page, JSON API, 3D lab)")
    serve.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    serve.add_argument("--port", type=int, default=8000, help="port to bind (default 8000)")
    serve.add_argument("--no-lab", action="store_true", help="do not start the 3D lab")
    serve.add_argument(
        "--cors-origin",
        action="append",
        default=[],
        metavar="ORIGIN",
        help="allow this origin to call the API from a browser (repeatable; default: none)",
    )
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.command == "serve":
        return serve(args)
    return 2


def serve(args: argparse.Namespace) -> int:
    import uvicorn

    from app import cache
    from app.main import create_app
    from app.warmup import warm_up

    print("rplab: deriving the model from the Lagrangian ...", end=" ", flush=True)
    seconds = warm_up()
    source = f" (loaded from {cache.cache_dir()})" if cache.loaded else ""
    print(f"done in {seconds:.2f} s{source}", flush=True)
    settings = Settings(
        host=args.host, port=args.port, lab=not args.no_lab, cors_origins=tuple(args.cors_origin)
    )
    print(f"rplab: open http://{args.host}:{args.port}/ in a browser", flush=True)
    # Start an answer-checking worker soon after start-up, so the first check is not a cold start.
    from app.check.pool import warm_in_background

    timer = threading.Timer(1.0, warm_in_background)
    timer.daemon = True
    timer.start()
    uvicorn.run(create_app(settings), host=args.host, port=args.port, log_level="warning")
    return 0


if __name__ == "__main__":
    sys.exit(main())
