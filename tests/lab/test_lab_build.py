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


def test_a_report_sent_before_the_view_is_laid_out_does_not_keep_the_panel_narrow(live_server) -> None:
    """A first report from a canvas still at its default 300 px, then the real 1280 px frame."""
    with SilentTab(live_server.url + "/lab/robot/RRP-polar/", timeout=30) as tab:
        tab.report_camera({**CAMERA, "image_width": 300, "image_height": 150})
        tab.wait_for_gui("q1 (rad)")
        tab.wait_until(lambda: panel_width(300) in panel_widths(tab))
        tab.report_camera({**CAMERA, "image_width": 1280, "image_height": 720})
        tab.wait_until(lambda: panel_widths(tab)[-1:] == [panel_width(1280)])
        # Docked, the 3D view is the frame less the panel: that smaller report keeps the panel.
        docked = 1280 - panel_width(1280)
        assert panel_width(docked) != panel_width(1280)
        tab.report_camera({**CAMERA, "image_width": docked, "image_height": 720})
        # A slider moved after them: its readout comes once both reports are handled (in order).
        tab.set_value("q1 (rad)", 1.0)
        tab.wait_until(lambda: tab.text_containing("q = (1 rad"))
        assert panel_widths(tab)[-1:] == [panel_width(1280)], panel_widths(tab)
