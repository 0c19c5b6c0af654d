"""A tab's lab is built even when its first camera report is late or never comes.

Viser builds a tab (on_client_connect) only on that report, which Viser's client sends once its 3D
view is laid out: a hidden tab, or one starved by a loaded machine, sends it late or never. The relay
then reports a stand-in camera (app.lab.proxy), and the tab's own report later fits its panel.
"""

import time

from app.lab.controls import panel_width
from app.lab.limits import CAMERA_GRACE_SECONDS
from app.lab.wire import CAMERA
from tests.viser_client import ViserClient


class SilentTab(ViserClient):
    """A tab that never reports its camera on its own (hidden, or too busy to lay out its 3D view)."""

    def send(self, message: dict) -> None:
        if message.get("type") != "ViewerCameraMessage":
            super().send(message)

    def report_camera(self, camera: dict) -> None:
        """The report the tab sends once its view is laid out at last."""
        super().send(camera)


def panel_widths(tab: ViserClient) -> list:
    with tab._cond:
        return [m.get("width") for m in tab.messages if m.get("type") == "GuiSetPanelWidthMessage"]


def test_a_tab_that_never_reports_its_camera_still_gets_its_lab(live_server) -> None:
    for path, label in (("/lab/ex4/", "Kd (N/m)"), ("/lab/robot/3R/", "q1 (rad)")):
        start = time.monotonic()
        with SilentTab(live_server.url + path, timeout=30) as tab:
            tab.wait_for_gui(label)
            waited = time.monotonic() - start
            assert CAMERA_GRACE_SECONDS - 0.5 <= waited, (path, waited)  # the stand-in, not a report
            assert not tab.closed.is_set(), tab.close_code  # the relay keeps a silent tab open


def test_the_tabs_own_report_fits_its_panel_after_the_stand_in(live_server) -> None:
    with SilentTab(live_server.url + "/lab/ex4/", timeout=30) as tab:
        tab.wait_for_gui("Kd (N/m)")
        time.sleep(0.5)  # the build's own messages are in
        before = panel_widths(tab)
        fitted = panel_width(900)  # a 900 px frame, as an embedded lab's
        assert fitted not in before  # a stand-in has no frame size to fit to
        tab.report_camera({**CAMERA, "image_width": 900, "image_height": 600})
        tab.wait_until(lambda: panel_widths(tab)[len(before) :] == [fitted])
