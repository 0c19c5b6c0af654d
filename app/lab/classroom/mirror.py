"""The shared session: the lab's own Session, drawn on a server-wide (broadcast) scene and GUI.

A lab Session draws into ``client.scene`` and ``client.gui``. Here the "client" is a facade over the
room's Viser server: its scene and display elements (markdown, html, uPlot charts, folders) are the
server's, so one setter reaches every follower at the cost of one. Its *inputs* (sliders, dropdowns,
checkboxes, buttons) are Shadow objects that live only in this process: Viser never hears of them,
so no follower can send them anything (Viser only applies a client's GuiUpdateMessage to input
elements it knows; display elements ignore it). Each shadow is shown to followers as a read-only
line (label, a <meter> for sliders, the value) where the control would have been.
"""

import html
import logging
import math
import threading
from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import viser

log = logging.getLogger("rplab.classroom")

# Controls whose state the status line shows instead (the exercise chooser and the player).
ON_STATUS_LINE = ("exercise", "t (s)", "speed", "loop")


def _decimals(step: float) -> int:
    """Digits after the point that a slider step shows (0.01 -> 2)."""
    if not step or not math.isfinite(step) or step >= 1:
        return 0
    return min(6, max(0, -math.floor(math.log10(step) + 1e-9)))


def readonly_html(kind: str, props: dict, value: Any) -> str:
    """How followers see one control: its label (with its unit), where it stands, its value."""
    label = html.escape(str(props.get("label", "")))
    if kind == "slider":
        lo, hi, step = float(props["min"]), float(props["max"]), float(props.get("step") or 0)
        shown = f"{float(value):.{_decimals(step)}f}"
        gauge = f"<meter min='{lo}' max='{hi}' value='{float(value)}' style='flex:1;min-width:60px'></meter>"
    elif kind == "checkbox":
        shown, gauge = ("on" if value else "off"), ""
    else:
        shown, gauge = html.escape(str(value)), ""
    return (
        "<div class='rp-readonly' style='display:flex;gap:8px;align-items:center;font-size:0.85em;"
        f"padding:1px 0'><span style='min-width:40%'>{label}</span>{gauge}<b>{shown}</b></div>"
    )


class Shadow:
    """A control of the shared session that exists on the server only (same API as a Viser handle)."""

    def __init__(self, kind: str, props: dict, value: Any, companion: Any | None):
        object.__setattr__(self, "_kind", kind)
        object.__setattr__(self, "_props", dict(props))
        object.__setattr__(self, "_value", value)
        object.__setattr__(self, "_callbacks", [])
        object.__setattr__(self, "_companion", companion)
        self._render()

    # -- the Viser handle API the lab uses
    @property
    def value(self) -> Any:
        return self._value

    @value.setter
    def value(self, value: Any) -> None:
        if self._kind != "button":
            value = type(self._value)(value)  # the handle's own type, as Viser casts
            if value == self._value:
                return
        object.__setattr__(self, "_value", value)
        self._render()
        event = SimpleNamespace(client=None, client_id=None, target=self)
        for callback in list(self._callbacks):
            callback(event)  # synchronously, like a Viser handle assigned from Python

    def on_update(self, callback: Callable) -> Callable:
        self._callbacks.append(callback)
        return callback

    on_click = on_update

    def remove(self) -> None:
        self._callbacks.clear()
        if self._companion is not None:
            self._companion.remove()
            object.__setattr__(self, "_companion", None)

    def __getattr__(self, name: str) -> Any:
        props = object.__getattribute__(self, "_props")
        if name in props:
            return props[name]
        raise AttributeError(name)

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "value":
            Shadow.value.fset(self, value)
            return
        self._props[name] = value
        self._render()

    def _render(self) -> None:
        companion = self._companion
        if companion is None:
            return
        if self._kind == "slider":
            lo, hi = float(self._props["min"]), float(self._props["max"])
            value = min(max(float(self._value), lo), hi)
        else:
            value = self._value
        content = readonly_html(self._kind, self._props, value)
        if companion.content != content:
            companion.content = content


class Folder:
    """A real server-wide folder that knows whether anything visible went into it."""

    def __init__(self, gui: "BroadcastGui", handle: viser.GuiFolderHandle):
        self._gui, self.handle, self.children = gui, handle, 0

    def __enter__(self) -> "Folder":
        self._gui._note_child()
        self._gui._stack.append(self)
        self.handle.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        self.handle.__exit__(*exc)
        self._gui._stack.pop()

    def remove(self) -> None:
        self.handle.remove()


class BroadcastGui:
    """``client.gui`` for the shared session: display elements broadcast, inputs shadowed."""

    def __init__(self, gui: viser.GuiApi):
        self._gui = gui
        self._stack: list[Folder] = []
        self.folders: list[Folder] = []

    def _note_child(self) -> None:
        for folder in self._stack:
            folder.children += 1

    def _shadow(self, kind: str, label: str, value: Any, **props) -> Shadow:
        companion = None
        if kind != "button" and label not in ON_STATUS_LINE:
            self._note_child()
            companion = self._gui.add_html("")
        return Shadow(kind, {"label": label, **props}, value, companion)

    # -- inputs: shadows
    def add_slider(self, label: str, min: float, max: float, step: float, initial_value: float, **kw):
        return self._shadow("slider", label, float(initial_value), min=min, max=max, step=step, **kw)

    def add_number(self, label: str, initial_value: float, **kw):
        return self._shadow("number", label, initial_value, **kw)

    def add_dropdown(self, label: str, options, initial_value: str | None = None, **kw):
        options = tuple(options)
        return self._shadow("dropdown", label, initial_value or options[0], options=options, **kw)

    def add_checkbox(self, label: str, initial_value: bool = False, **kw):
        return self._shadow("checkbox", label, bool(initial_value), **kw)

    def add_button(self, label: str, **kw):
        return self._shadow("button", label, False, **kw)

    # -- display elements and folders: the server's own, seen by every follower
    def add_folder(self, label: str, **kw) -> Folder:
        folder = Folder(self, self._gui.add_folder(label, **kw))
        self.folders.append(folder)
        return folder

    def add_markdown(self, *args, **kw):
        self._note_child()
        return self._gui.add_markdown(*args, **kw)

    def add_html(self, *args, **kw):
        self._note_child()
        return self._gui.add_html(*args, **kw)

    def add_uplot(self, *args, **kw):
        self._note_child()
        return self._gui.add_uplot(*args, **kw)

    def prune_empty_folders(self) -> None:
        """Remove folders that received nothing followers can see (e.g. the player's)."""
        for folder in [f for f in self.folders if f.children == 0]:
            folder.remove()
        self.folders.clear()


class BroadcastCamera:
    """``client.camera`` for the shared session: the initial view of every tab, and the live followers'."""

    def __init__(self, server: viser.ViserServer, live: Callable[[], viser.ClientHandle | None]):
        self._server, self._live = server, live

    def _set(self, initial_name: str, name: str, value) -> None:
        setattr(self._server.initial_camera, initial_name, value)  # late joiners, and "reset view"
        client = self._live()  # the hub's client: its camera messages reach every follower
        if client is not None:
            setattr(client.camera, name, value)

    @property
    def up_direction(self):
        return self._server.initial_camera.up

    @up_direction.setter
    def up_direction(self, value) -> None:
        self._set("up", "up_direction", value)

    @property
    def position(self):
        return self._server.initial_camera.position

    @position.setter
    def position(self, value) -> None:
        self._set("position", "position", value)

    @property
    def look_at(self):
        return self._server.initial_camera.look_at

    @look_at.setter
    def look_at(self, value) -> None:
        self._set("look_at", "look_at", value)


class BroadcastClient:
    """What a lab Session takes for its client, drawing for the whole room at once."""

    client_id = -1

    def __init__(self, server: viser.ViserServer, live: Callable[[], viser.ClientHandle | None]):
        self.scene = server.scene
        self.gui = BroadcastGui(server.gui)
        self.camera = BroadcastCamera(server, live)
        self.flush = server.flush  # send what is buffered now, to every follower


class LatestWorker:
    """One thread that runs the latest submitted job; older pending jobs are dropped (latest wins)."""

    def __init__(self, name: str):
        self._cond = threading.Condition()
        self._job: Callable[[], None] | None = None
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, job: Callable[[], None]) -> None:
        with self._cond:
            self._job = job
            self._cond.notify()

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._job is None and not self._stopped:
                    self._cond.wait()
                if self._stopped:
                    return
                job, self._job = self._job, None
            try:
                job()
            except Exception:  # a failed job must not end the worker
                log.exception("shared session update failed")

    def stop(self) -> None:
        with self._cond:
            self._stopped = True
            self._cond.notify()
        self._thread.join(timeout=2.0)
