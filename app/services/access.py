"""Who may drive: the presenter's secret, the machine's network address, the URLs and their QR code;
in exam mode, who may see a variant's answers (the lecturer, who holds the same secret).

The machine's address is read from its own interface table (``ip -j addr``, netlink: no packet
leaves the machine); nothing is ever sent to another host to find it.
"""

import hmac
import ipaddress
import json
import secrets
import shutil
import subprocess

import segno
from starlette.requests import HTTPConnection

SECRET_BYTES = 24  # 192 bits


def new_secret() -> str:
    """A fresh presenter's secret (URL-safe, 192 random bits from the OS)."""
    return secrets.token_urlsafe(SECRET_BYTES)


def is_presenter(given: str | None, secret: str) -> bool:
    """True only for the exact secret, compared in constant time (an empty secret admits no one)."""
    if not secret or not given:
        return False
    return hmac.compare_digest(given.encode("utf-8", "surrogatepass"), secret.encode("utf-8"))


def pick_address(interfaces: list[dict]) -> str | None:
    """The best IPv4 address for students from `ip -j addr` output: up, not loopback, private first."""
    found: list[tuple[int, str]] = []
    for iface in interfaces:
        if "UP" not in iface.get("flags", ()) or "LOOPBACK" in iface.get("flags", ()):
            continue
        for info in iface.get("addr_info", ()):
            if info.get("family") != "inet" or info.get("scope", "global") != "global":
                continue
            try:
                address = ipaddress.IPv4Address(info.get("local", ""))
            except ipaddress.AddressValueError:
                continue
            if address.is_loopback or address.is_link_local:
                continue
            found.append((0 if address.is_private else 1, str(address)))
    return min(found)[1] if found else None


def network_address() -> str | None:
    """This machine's address on its local network, or None if it has none (or no `ip` tool)."""
    ip = shutil.which("ip")
    if ip is None:
        return None
    try:
        out = subprocess.run([ip, "-j", "-4", "addr"], capture_output=True, text=True, timeout=5, check=True)
        return pick_address(json.loads(out.stdout or "[]"))
    except (OSError, subprocess.SubprocessError, ValueError):
        return None


def bind_host(host: str | None, classroom: bool) -> str:
    """The address to bind: --host if given; the network address in classroom mode; else 127.0.0.1."""
    if host:
        return host
    if classroom:
        return network_address() or "127.0.0.1"
    return "127.0.0.1"


def url_host(bound: str) -> str:
    """The host to put in printed URLs: the bound address, or the network address for 0.0.0.0 / ::."""
    if bound in ("0.0.0.0", "::", ""):
        return network_address() or "127.0.0.1"
    return f"[{bound}]" if ":" in bound else bound


def students_url(base: str) -> str:
    return f"{base.rstrip('/')}/classroom/"


def presenter_url(base: str, secret: str) -> str:
    return f"{base.rstrip('/')}/classroom/presenter/{secret}/"


def qr_terminal(text: str) -> str:
    """A QR code of `text` drawn with half-block characters, for the terminal."""
    import io

    out = io.StringIO()
    segno.make(text, error="m").terminal(out=out, compact=True, border=2)
    return out.getvalue()


def qr_svg(text: str, scale: int = 6) -> str:
    """A QR code of `text` as an inline SVG element."""
    return segno.make(text, error="m").svg_inline(scale=scale, border=2, dark="#111", light="#fff")


# The lecturer's cookie, set once the secret is traded for it (app.api.lecturer).
COOKIE = "rplab_lecturer"


def secret_of(request: HTTPConnection) -> str:
    """The course's secret this app was started with (its settings)."""
    return request.app.state.settings.classroom_secret


def is_lecturer(request: HTTPConnection) -> bool:
    """The request carries the lecturer's secret, as a bearer token or as the lecturer's cookie."""
    scheme, _, token = request.headers.get("authorization", "").partition(" ")
    given = token.strip() if scheme.lower() == "bearer" else request.cookies.get(COOKIE)
    return is_presenter(given, secret_of(request))


def answers_shown(request: HTTPConnection) -> bool:
    """A variant's answers may be shown: always in practice mode, to the lecturer in exam mode."""
    return not request.app.state.settings.exam or is_lecturer(request)
