"""The Control folder in a real Chromium: a law is chosen in its dropdown (the gains' units follow), the
closed loop is simulated, its error chart drawn and its readout shown, and the played loop pauses; the
contact sub-folder's hybrid law and the regulation folder's gravity learning draw their charts.

One test only: Chromium rendering a WebGL scene takes both cores of this machine.
"""

import re

from tests.lab.test_robot_workbench_browser import choose, dismiss_toast, drawn, only_local

READOUT = re.compile(r"^-?[0-9.]+(e-?[0-9]+)? rad$")


def test_the_control_folder_is_usable_in_chromium(browser, live_server, artifacts):
    requests: list[str] = []
    errors: list[str] = []
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    page.on("request", lambda r: requests.append(r.url))
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(live_server.url + "/lab/robot/2R/")
        page.get_by_text("Control", exact=True).wait_for(timeout=120000)
        dismiss_toast(page)
        page.get_by_text("Control", exact=True).click()
        choose(page, "law", "computed torque")
        page.get_by_text("Kp,1 (1/s²)", exact=True).wait_for(timeout=30000)  # the units follow the law
        page.get_by_role("button", name="simulate the closed loop").click()
        readout = page.locator("#control-error")
        readout.wait_for(state="attached", timeout=120000)
        assert READOUT.match(readout.inner_text().strip()), readout.inner_text()
        assert page.locator("#control-max-tau").inner_text().count("N m") == 2
        drawn(page, "e(t) = q_d(t) − q(t), the tracking error")
        # the loop plays once simulated (the only Pause shown); pressed, it pauses
        playing = page.get_by_role("button", name="Pause", exact=True)
        playing.wait_for(timeout=30000)
        plays = page.get_by_role("button", name="Play", exact=True).count()
        playing.click()
        page.wait_for_function(
            "(n) => [...document.querySelectorAll('button')].filter(b => b.innerText.trim() === 'Play').length > n",
            arg=plays,
            timeout=30000,
        )
        page.screenshot(path=str(artifacts / "robot_lab_2R_control.png"))
        # the contact sub-folder's hybrid law: the surface's force and the tangential velocity charted
        page.get_by_text("Contact: the tool against a wall or on a surface", exact=True).click()
        choose(page, "contact law", "hybrid force/velocity on a rigid surface")
        page.get_by_role("button", name="simulate the contact").click()
        page.locator("#hybrid-natural").wait_for(state="attached", timeout=120000)
        drawn(page, "v_t(t), the tool's velocity along the surface (dashed: the set v_t)")
        drawn(page, "f(t), the surface's normal force on the tool (dashed: F_n)")
        # the regulation folder's iterative gravity learning: its per-iteration charts
        page.get_by_text("Exercise types on this robot", exact=True).click()
        page.get_by_text("PD + gravity compensation to q_d", exact=True).click()
        choose(page, "regulation law", "PD + iterative gravity learning")
        page.get_by_role("button", name="simulate", exact=True).click()
        page.locator("#learning-condition").wait_for(state="attached", timeout=120000)
        drawn(page, "‖q_d − q_i‖ per iteration i, the learning's steady-state error")
        drawn(page, "u_i per iteration i, the learned feedforward (dashed: g(q_d))")
        page.screenshot(path=str(artifacts / "robot_lab_2R_contact_learning.png"))
    finally:
        page.close()
    assert not errors, errors
    assert only_local(requests) == {"127.0.0.1"}
