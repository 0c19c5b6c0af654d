"""A headless Viser websocket client: what a browser tab does, minus the rendering.

Protocol (Viser 1.1.1, as viser/infra/_infra.py and viser/_messages.py implement it):
* subprotocol ``viser-v{version}``; the websocket URL is the page URL without its trailing slash;
* the client becomes a "client" (on_client_connect fires) after its first ViewerCameraMessage;
* server -> client frames: ``[u64 inner_len][u64 zstd_len][zstd(msgpack window)][pad][raw buffers]``,
  a window being ``{"messages": [...], "timestampSec", "binaryBufferLengths"}``;
* client -> server: one msgpack dict per frame, e.g. ``{"type": "GuiUpdateMessage", "uuid", "updates"}``.

Usage::

    with ViserClient("http://127.0.0.1:8000/lab/ex5/") as c:
        c.wait_for_gui("T (s)")
        c.set_value("T (s)", 1.0)
        c.wait_until(lambda: "INFEASIBLE" in c.text_containing("T*"))
"""

import threading
import time
from collections.abc import Callable
from typing import Any
from urllib.parse import urlsplit

import msgspec
import numpy as np
import zstandard
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from app.lab.wire import CAMERA, SUBPROTOCOL

# Create messages of GUI elements: every "Gui...Message" with a uuid and props, except the updates.
_NOT_CREATE = {"GuiUpdateMessage", "GuiRemoveMessage", "GuiCloseModalMessage", "GuiActivateTabMessage"}


def websocket_url(page_url: str) -> str:
    """The websocket URL Viser's client derives from its page URL: same path, no trailing slash."""
    parts = urlsplit(page_url)
    scheme = "wss" if parts.scheme == "https" else "ws"
    return f"{scheme}://{parts.netloc}{parts.path.rstrip('/')}"


def decode_window(frame: bytes) -> list[dict[str, Any]]:
    """The messages of one server frame, numpy buffers restored as arrays."""
    inner_len = int.from_bytes(frame[0:8], "little")
    zstd_len = int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(frame[16 : 16 + zstd_len], max_output_size=inner_len)
    window = msgspec.msgpack.decode(inner)
    buffers, offset = [], 16 + zstd_len
    for length in window.get("binaryBufferLengths", ()):
        offset += (8 - offset % 8) % 8
        buffers.append(frame[offset : offset + length])
        offset += length
    return [_restore(m, buffers) for m in window["messages"]]


def _restore(obj: Any, buffers: list[bytes]) -> Any:
    if isinstance(obj, dict):
        if "__binary_index" in obj and "dtype" in obj:
            return np.frombuffer(buffers[obj["__binary_index"]], dtype=np.dtype(obj["dtype"]))
        return {k: _restore(v, buffers) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_restore(v, buffers) for v in obj]
    return obj


class ViserClient:
    """One headless tab: connects, identifies itself with a camera, mirrors the GUI it is sent."""

    # What a wait gives the server by default: it ends at the awaited message, so a generous deadline
    # costs nothing when things go well, and a starved machine (load 8-10) took more than 20 s.
    def __init__(self, page_url: str, timeout: float = 60.0, headers: dict | None = None, ssl=None):
        self.url = websocket_url(page_url)
        self.timeout = timeout
        self.headers = headers  # extra handshake headers (a cookie, the internal token of in-process labs)
        self.ssl = ssl  # an ssl.SSLContext for wss:// URLs
        self.response_headers: dict[str, str] = {}
        self.messages: list[dict[str, Any]] = []
        self.gui: dict[str, dict[str, Any]] = {}  # uuid -> {"type", "value", "props"}
        self.closed = threading.Event()
        self.close_code: int | None = None
        self._cond = threading.Condition()
        self._ws = None
        self._reader: threading.Thread | None = None

    # -- connection
    def connect(self) -> "ViserClient":
        self._ws = connect(
            self.url,
            subprotocols=[SUBPROTOCOL],
            max_size=None,
            compression=None,
            open_timeout=self.timeout,
            additional_headers=self.headers,
            ssl=self.ssl,
        )
        self.response_headers = {k.lower(): v for k, v in self._ws.response.headers.raw_items()}
        self._reader = threading.Thread(target=self._read, name="viser-client-reader", daemon=True)
        self._reader.start()
        self.send(CAMERA)
        return self

    def close(self) -> None:
        if self._ws is not None:
            self._ws.close()
        if self._reader is not None:
            self._reader.join(timeout=self.timeout)

    def __enter__(self) -> "ViserClient":
        return self.connect()

    def __exit__(self, *exc) -> None:
        self.close()

    def send(self, message: dict[str, Any]) -> None:
        self._ws.send(msgspec.msgpack.encode(message))

    def _read(self) -> None:
        try:
            for frame in self._ws:
                if isinstance(frame, str):
                    continue
                decoded = decode_window(frame)
                with self._cond:
                    for m in decoded:
                        self._apply(m)
                    self.messages.extend(decoded)
                    self._cond.notify_all()
        except ConnectionClosed:
            pass
        finally:
            self.close_code = getattr(self._ws, "close_code", None)
            self.closed.set()
            with self._cond:
                self._cond.notify_all()

    def _apply(self, m: dict[str, Any]) -> None:
        kind = m.get("type", "")
        if kind == "GuiUpdateMessage" and m["uuid"] in self.gui:
            entry = self.gui[m["uuid"]]
            for key, value in m["updates"].items():
                if key == "value":
                    entry["value"] = value
                else:
                    entry["props"][key] = value
        elif kind == "GuiRemoveMessage":
            self.gui.pop(m["uuid"], None)
        elif kind.startswith("Gui") and kind not in _NOT_CREATE and "props" in m and "uuid" in m:
            self.gui[m["uuid"]] = {"type": kind, "value": m.get("value"), "props": dict(m["props"])}

    # -- waiting
    def wait_until(self, predicate: Callable[[], Any], timeout: float | None = None) -> Any:
        """Block until predicate() is truthy (evaluated under the message lock); return its value."""
        deadline = time.monotonic() + (timeout or self.timeout)
        with self._cond:
            while True:
                value = predicate()
                if value:
                    return value
                remaining = deadline - time.monotonic()
                if remaining <= 0 or self.closed.is_set():
                    raise TimeoutError(f"condition not met within {timeout or self.timeout} s ({self.url})")
                self._cond.wait(min(remaining, 0.1))

    def wait_for_gui(self, label: str, timeout: float | None = None) -> str:
        """Wait until a GUI element with this label exists; return its uuid."""
        return self.wait_until(lambda: self.find(label), timeout)

    # -- the mirrored GUI
    def find(self, label: str) -> str | None:
        """uuid of the (first) GUI element whose label is exactly `label`."""
        for uuid, entry in list(self.gui.items()):
            if entry["props"].get("label") == label:
                return uuid
        return None

    def value(self, label: str) -> Any:
        uuid = self.find(label)
        return None if uuid is None else self.gui[uuid]["value"]

    def texts(self) -> list[str]:
        """The content of every markdown and html element, in arrival order."""
        out = []
        for entry in list(self.gui.values()):
            props = entry["props"]
            text = props.get("content", props.get("_markdown"))
            if isinstance(text, str):
                out.append(text)
        return out

    def text_containing(self, needle: str) -> str:
        """The first markdown/html content that contains `needle` ('' if none)."""
        return next((t for t in self.texts() if needle in t), "")

    def wait_for_text(self, needle: str, expected: str, timeout: float | None = None) -> str:
        """Wait until the content containing `needle` shows `expected`: a readout is sent after its charts."""
        try:
            return self.wait_until(
                lambda: expected in self.text_containing(needle) and self.text_containing(needle), timeout
            )
        except TimeoutError:
            raise AssertionError(f"{expected!r} never shown in {self.text_containing(needle)!r}") from None

    def set_value(self, label: str, value: Any) -> None:
        """What a user does moving a slider / typing a number: a GuiUpdateMessage with the new value."""
        uuid = self.find(label)
        if uuid is None:
            raise KeyError(f"no GUI element labelled {label!r}")
        with self._cond:
            self.gui[uuid]["value"] = value
        self.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}})

    def click(self, label: str) -> None:
        """Press a button."""
        self.set_value(label, True)

    def count(self, kind: str) -> int:
        """How many messages of this type arrived so far."""
        with self._cond:
            return sum(1 for m in self.messages if m.get("type") == kind)
