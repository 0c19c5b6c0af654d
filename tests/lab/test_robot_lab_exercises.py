"""The lab's exercise-type folders chart what the solvers compute: p(t) and its integral, τ(t) and the
bounds at a chosen T, and the PD + gravity compensation regulation, which matches its API route.

Real server process, real websocket clients (tests.viser_client): the charts' data is read off the
wire as a browser would receive it.
"""

import time

import httpx
import numpy as np
import pytest

from app import robots
from app.lab.panels import Motion
from app.robots.exercises.equilibria import pd_gravity_compensation
from app.robots.exercises.min_time import inverse_dynamics, min_motion_time
from app.robots.exercises.momentum import momentum_integral
from app.robots.exercises.motion import motion
from tests.viser_client import ViserClient

SETTLE = 0.5  # s for typed inputs to land before a click (separate callbacks on Viser's pool)


def chart(client: ViserClient, title: str) -> dict | None:
    """The uPlot chart with this title: its props as last sent (data, visible)."""
    for entry in list(client.gui.values()):
        if entry["type"] == "GuiUplotMessage" and entry["props"].get("title") == title:
            return entry["props"]
    return None


def drawable(props: dict) -> bool:
    """Whether uPlot draws the chart's series (not its shading): measured in Chromium, its own y range
    draws nothing where a value is NaN or the values spread by less than about 1e-7 of their size, so
    such a chart must carry a y range, and one that holds its finite values."""
    values = np.concatenate([np.asarray(a, dtype=float) for a in props["data"][1:-1]])
    finite = values[np.isfinite(values)]
    given = props["scales"].get("y")
    if given is not None:
        low, high = given["range"]
        return not given["auto"] and low < high and bool(np.all((finite >= low) & (finite <= high)))
    size = float(np.abs(values).max())
    return bool(np.all(np.isfinite(values))) and (size == 0.0 or float(np.ptp(values)) > 1e-6 * size)


def series(client: ViserClient, title: str) -> list[np.ndarray] | None:
    """The chart's x and y arrays if it is shown with more than its two placeholder points."""
    props = chart(client, title)
    if props is None or not props.get("visible", True):
        return None
    data = [np.asarray(a, dtype=float) for a in props["data"]]
    return data if len(data[0]) > 2 else None


def labels(client: ViserClient, prefix: str) -> list[str]:
    """The labels of the GUI elements starting with prefix, in the order they were made."""
    return [
        e["props"]["label"]
        for e in list(client.gui.values())
        if e["props"].get("label", "").startswith(prefix)
    ]


def buttons(client: ViserClient) -> list[tuple[str, str]]:
    """(uuid, label) of every button, in the order they were made."""
    return [(u, e["props"]["label"]) for u, e in list(client.gui.items()) if e["type"] == "GuiButtonMessage"]


def played_on_the_robot(c: ViserClient, d, time_label: str, t, q, title: str) -> None:
    """The folder's motion plays on the robot: scrubbed, the robot stands at q there and the chart marks t;
    started, it pauses the lab's own motion (one player at a time)."""
    players = [(u, label) for u, label in buttons(c) if label in ("Play", "Pause")]
    # a player's scrubber is made right after its button (whatever its label: λ for the self-motion)
    entries = list(c.gui.items())
    scrubbers = [
        entries[k + 1][1]["props"]["label"] for k, (u, e) in enumerate(entries[:-1]) if u in dict(players)
    ]
    mine = scrubbers.index(time_label)
    assert [label for _, label in players][mine] == "Pause"  # it plays once computed
    c.send({"type": "GuiUpdateMessage", "uuid": players[mine][0], "updates": {"value": True}})  # pause
    c.wait_until(
        lambda: buttons(c) and [label for u, label in buttons(c) if u == players[mine][0]] == ["Play"]
    )
    half = float(t[-1]) / 2
    c.set_value(time_label, half)
    k = Motion(t, q).index(half)
    frames = robots.compiled(d).frames(np.asarray(q[k]), d.values)
    c.wait_until(
        lambda: (
            (p := last_position(c, f"/robot/f{d.n}")) is not None
            and np.allclose(p, frames[d.n][:3, 3], atol=1e-6)
        )
    )
    c.wait_until(lambda: np.array_equal(series(c, title)[-1], (np.asarray(t) <= half + 1e-9).astype(float)))
    # the lab's own motion started, then this one again: the later one plays, the other pauses
    lab_player = players[0][0]
    c.send({"type": "GuiUpdateMessage", "uuid": lab_player, "updates": {"value": True}})
    c.wait_until(lambda: [label for u, label in buttons(c) if u == lab_player] == ["Pause"])
    c.send({"type": "GuiUpdateMessage", "uuid": players[mine][0], "updates": {"value": True}})
    try:
        c.wait_until(
            lambda: (
                [label for u, label in buttons(c) if u in (lab_player, players[mine][0])] == ["Play", "Pause"]
            ),
            timeout=10,
        )
    except TimeoutError:
        raise AssertionError(
            [label for u, label in buttons(c) if u in (lab_player, players[mine][0])]
        ) from None


def joint_texts(client: ViserClient, n: int, variable: str) -> list[str]:
    return [client.value(f"q{i}({variable})") for i in range(1, n + 1)]


@pytest.mark.parametrize("name", ["2R", "3R", robots.EXAM])
def test_momentum_and_min_time_charts_hold_the_solvers_series(live_server, name):
    d = robots.robot(name)
    n = d.n
    with ViserClient(f"{live_server.url}/lab/robot/{name}/", timeout=60) as c:
        c.wait_for_gui("compute h")
        assert series(c, "p(t) = M(q) q̇") is None  # hidden until there is an answer
        c.click("compute h")
        p_data = c.wait_until(lambda: series(c, "p(t) = M(q) q̇"))
        H_data = c.wait_until(lambda: series(c, "∫₀ᵗ p dt, the running integral (h at t = T)"))
        q = motion(d, joint_texts(c, n, "t"), "t")
        T = c.value("T (s)")
        r = momentum_integral(d, q, T, samples=201)
        assert len(p_data) == len(H_data) == n + 2  # t, one series per joint, the elapsed shading
        for data in (p_data, H_data):
            assert all(np.all(np.isfinite(a)) for a in data)
            np.testing.assert_allclose(data[0], r.t)
        np.testing.assert_allclose(np.array(p_data[1 : n + 1]).T, r.p, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.array(H_data[1 : n + 1]).T, r.running, rtol=1e-12, atol=1e-12)
        assert np.abs(r.p).max() > 1e-3  # the chart shows a moving robot, not zeros
        played_on_the_robot(c, d, "t, momentum (s)", r.t, r.q, "p(t) = M(q) q̇")
        # the running integral ends at h (an independent route: adaptive quadrature of p)
        np.testing.assert_allclose(np.array(H_data[1 : n + 1])[:, -1], r.h, rtol=1e-6, atol=1e-9)

        c.click("compute T*")
        titles = [f"τ{i}(t) at T and ±τmax,{i}" for i in range(1, n + 1)]
        charts = [c.wait_until(lambda t=t: series(c, t)) for t in titles]
        path = motion(d, joint_texts(c, n, "s"), "s")
        T = c.value("duration T (s), t = s T")
        expected = inverse_dynamics(d, path, T, samples=201)
        T_star = min_motion_time(d, path, [100.0] * n).T_star
        assert T_star is not None and T_star > 0
        for i, data in enumerate(charts):
            assert all(np.all(np.isfinite(a)) for a in data)
            np.testing.assert_allclose(data[0], expected["t"])
            np.testing.assert_allclose(data[1], expected["tau"][:, i], rtol=1e-12, atol=1e-9)
            np.testing.assert_allclose(data[2], 100.0)
            np.testing.assert_allclose(data[3], -100.0)

        # Below T*: a warning that cannot be missed; "use T = T*" makes it feasible.
        c.set_value("duration T (s), t = s T", T_star / 2)
        c.wait_until(lambda: "&lt; T* =" in c.text_containing("T* ="))
        fast = c.wait_until(
            lambda: (s := series(c, titles[0])) is not None and np.isclose(s[0][-1], T_star / 2) and s
        )
        assert all(np.all(np.isfinite(a)) for a in fast)
        c.click("use T = T*")
        c.wait_until(lambda: "≥ T*: feasible" in c.text_containing("T* ="))
        assert c.value("duration T (s), t = s T") == pytest.approx(T_star)
    assert "Traceback" not in live_server.new_log()


def last_position(client: ViserClient, name: str) -> np.ndarray | None:
    """Where the lab last put a scene node."""
    with client._cond:
        m = next(
            (
                m
                for m in reversed(client.messages)
                if m["type"] == "SetPositionMessage" and m.get("name") == name
            ),
            None,
        )
    return None if m is None else np.asarray(m["position"], dtype=float)


@pytest.mark.parametrize("name", ["3R", "PRP"])
def test_the_lab_regulates_to_q_d_as_the_pd_gravity_route_does(live_server, name):
    d = robots.robot(name)
    n = d.n
    with ViserClient(f"{live_server.url}/lab/robot/{name}/", timeout=60) as c:
        c.wait_for_gui("simulate")
        q_d_labels = labels(c, "q_d,")
        assert len(q_d_labels) == n
        q_d = [c.value(label) for label in q_d_labels]
        q_d[0] = q_d[0] - 0.2  # a goal typed by the user
        c.set_value(q_d_labels[0], q_d[0])
        time.sleep(SETTLE)
        c.click("simulate")
        title = "q(t) converging to q_d"
        data = c.wait_until(lambda: series(c, title))
        error = c.wait_until(lambda: series(c, "‖q_d − q(t)‖, the distance left"))
        q0 = [c.value(f"q{i} ({'rad' if k == 'R' else 'm'})") for i, k in enumerate(d.joint_types, 1)]
        KP = [c.value(label) for label in labels(c, "KP,")]
        KD = [c.value(label) for label in labels(c, "KD,")]
        body = {
            "robot": name,
            "q_d": q_d,
            "KP": KP,
            "KD": KD,
            "q0": q0,
            "duration": c.value("duration of the regulation (s)"),
        }
        route = httpx.post(f"{live_server.url}/api/robots/pd-gravity", json=body, timeout=60).json()
        assert all(np.all(np.isfinite(a)) for a in data + error)
        np.testing.assert_allclose(data[0], route["t"])
        np.testing.assert_allclose(np.array(data[1 : n + 1]).T, route["q"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(np.array(data[n + 1 : 2 * n + 1]).T, np.tile(q_d, (len(route["t"]), 1)))
        np.testing.assert_allclose(error[1], np.linalg.norm(np.array(route["q"]) - q_d, axis=1), atol=1e-12)
        # it converges: the distance left shrinks to (nearly) nothing, as the route says
        assert route["final_error"] < 1e-2 < error[1][0]
        c.wait_for_text("regulation-error", f"{route['final_error']:.4g}")
        # paused and scrubbed to the end, the robot stands at q(T) (frame n where the compiled frames put it)
        c.click("Pause")  # the regulation plays once simulated; the lab's own motion is paused ("Play")
        c.wait_until(lambda: c.find("Pause") is None)
        c.set_value("t, regulation (s)", float(route["t"][-1]))
        frames = robots.compiled(d).frames(np.array(route["q"][-1]), d.values)
        c.wait_until(
            lambda: (
                (p := last_position(c, f"/robot/f{n}")) is not None
                and np.allclose(p, frames[n][:3, 3], atol=1e-6)
            )
        )
        # a gain out of its range (a crafted message) is a message naming the field, not a crash
        c.set_value(labels(c, "KP,")[0], -5.0)
        time.sleep(SETTLE)
        c.click("simulate")
        c.wait_until(lambda: "⚠ KP: numbers in" in c.text_containing("KP"))
        assert series(c, title) is None
    assert "Traceback" not in live_server.new_log()


@pytest.mark.parametrize("name", ["2R", "PRP", "3R-spatial"])
def test_regulation_error_series_and_its_energy_balance(name):
    """The error series is |q_d - q(t)|, and V = q̇ᵀM q̇/2 + eᵀKP e/2 loses exactly ∫ q̇ᵀ KD q̇ dt."""
    d = robots.robot(name)
    f = robots.compiled(d)
    n = d.n
    q_d, q0 = np.full(n, 0.4), np.full(n, 0.1)
    KP, KD = np.linspace(40, 80, n), np.linspace(8, 12, n)
    r = pd_gravity_compensation(d, q_d, KP, KD, q0, None, 3.0, 3001)
    np.testing.assert_allclose(r.error, np.linalg.norm(q_d - r.q, axis=1), atol=1e-15)
    assert r.final_error == r.error[-1]
    e = q_d - r.q
    V = 0.5 * np.einsum("ni,nij,nj->n", r.dq, f.M(r.q, d.values), r.dq) + 0.5 * np.einsum(
        "ni,i,ni->n", e, KP, e
    )
    assert np.all(np.diff(V) <= 1e-9 * V[0])  # a Lyapunov function: never increases
    dissipated = np.trapezoid(np.einsum("ni,i,ni->n", r.dq, KD, r.dq), r.t)
    assert V[0] - V[-1] == pytest.approx(dissipated, rel=1e-4)


def charts_are_finite(client: ViserClient) -> bool:
    """Every chart the tab was sent holds finite numbers only."""
    return all(
        np.all(np.isfinite(np.asarray(a, dtype=float)))
        for e in list(client.gui.values())
        if e["type"] == "GuiUplotMessage"
        for a in e["props"]["data"]
    )


def test_hostile_exercise_inputs_say_so_and_never_chart_nan(live_server):
    p_title, tau_title = "p(t) = M(q) q̇", "τ2(t) at T and ±τmax,2"
    with ViserClient(f"{live_server.url}/lab/robot/2R/", timeout=60) as c:
        c.wait_for_gui("compute h")
        valid = c.value("q1(t)")
        for text, shown in (
            ("1/t", "not finite on [0, T]"),  # a division by zero at t = 0
            ("exp(1000*t)", "not finite on [0, T]"),  # overflow
            ("sin(", "q(t)[0]: an expression in t"),  # a typing slip
        ):
            c.set_value("q1(t)", valid)
            time.sleep(SETTLE)
            c.click("compute h")
            c.wait_until(lambda: series(c, p_title))
            c.set_value("q1(t)", text)
            time.sleep(SETTLE)
            c.click("compute h")
            c.wait_until(lambda shown=shown: shown in c.text_containing(shown))
            c.wait_until(lambda: series(c, p_title) is None)  # no stale chart beside the message
            assert charts_are_finite(c)
        c.click("compute T*")
        c.wait_until(lambda: series(c, tau_title))
        c.set_value("q2(s)", "exp(1000*s)")
        time.sleep(SETTLE)
        c.click("compute T*")
        c.wait_until(lambda: "not finite on [0, 1]" in c.text_containing("not finite on [0, 1]"))
        c.wait_until(lambda: series(c, tau_title) is None)
        c.set_value("q2(s)", "s")
        c.set_value("τmax,2 (N m)", 1e-3)  # gravity alone needs more: infeasible for every T
        time.sleep(SETTLE)
        c.click("compute T*")
        c.wait_until(lambda: "INFEASIBLE for every T" in c.text_containing("INFEASIBLE"))
        assert c.wait_until(lambda: series(c, tau_title))  # τ(t) at T, against the bound it leaves
        c.set_value("duration T (s), t = s T", -1.0)  # out of range (a crafted message)
        c.wait_until(lambda: "⚠ T: the duration" in c.text_containing("⚠ T"))
        c.wait_until(lambda: series(c, tau_title) is None)
        assert charts_are_finite(c)
        text = " ".join(c.texts()).lower()
        assert "nan" not in text and "traceback" not in text
    assert "Traceback" not in live_server.new_log()


@pytest.mark.parametrize("name", ["2R", "3R", robots.EXAM])
def test_the_sampled_series_the_lab_charts_agree_with_independent_routes(name):
    """p(t) from Newton-Euler's M at the sampled q times q̇ by finite differences of those samples; its
    Simpson integral is h; τ(t) along q(t/T) at the sampled q is Newton-Euler's inverse dynamics."""
    from scipy.integrate import simpson

    from app.robots.newton_euler import NewtonEuler

    d = robots.robot(name)
    ne = NewtonEuler(d)
    texts = [
        f"{0.2 * i} + 0.5*sin(1.3*t + {i})" if k == "R" else "0.3 + 0.1*t^2"
        for i, k in enumerate(d.joint_types)
    ]
    r = momentum_integral(d, motion(d, texts, "t"), 2.0, samples=2001)
    dq = np.gradient(r.q, r.t, axis=0, edge_order=2)
    p = np.einsum("nij,nj->ni", ne.M(r.q), dq)
    np.testing.assert_allclose(r.p[1:-1], p[1:-1], atol=1e-5 * np.abs(r.p).max())
    np.testing.assert_allclose(simpson(r.p, x=r.t, axis=0), r.h, rtol=1e-8, atol=1e-10)
    path = motion(d, [t.replace("t", "s") for t in texts], "s")
    T = 1.5
    series_ = inverse_dynamics(d, path, T, samples=2001)
    t, q = series_["t"], series_["q"]
    dq = np.gradient(q, t, axis=0, edge_order=2)
    ddq = np.gradient(dq, t, axis=0, edge_order=2)
    tau = ne.tau(q, dq, ddq)
    np.testing.assert_allclose(series_["tau"][5:-5], tau[5:-5], atol=1e-4 * np.abs(series_["tau"]).max())
