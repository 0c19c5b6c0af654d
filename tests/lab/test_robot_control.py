"""The lab's Control folder: its charts are the engine's closed loop for the same inputs, a loop too
stiff to simulate is the engine's message (and the folder works on), and the played loop moves the robot;
the regulation folder's iterative gravity learning is the engine's, iteration by iteration.

A real server process and a real websocket client (tests.viser_client): the charts' data is read off
the wire as a browser would receive it, and compared with app.robots.control's simulate called here on
the same robot, law, reference and model error, built from the engine's own pieces.
"""

import math
import time
from html import escape

import numpy as np
import pytest

from app import robots
from app.lab.controls import fmt
from app.lab.robot_control import exciting_reference, sine_reference
from app.robots import units
from app.robots.control import regulation
from app.robots.control.gravity_bound import gravity_bound
from app.robots.control.laws import (
    Reference,
    computed_torque,
    constant_reference,
    gain_matrix,
    pd_constant_gravity,
    pd_gravity,
)
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.control.tracking import passivity, pd_feedforward
from tests.lab.test_robot_lab_exercises import SETTLE, chart, drawable, labels, played_on_the_robot, series
from tests.viser_client import ViserClient

E_CHART = "e(t) = q_d(t) − q(t), the tracking error"
TAU_CHART = "τ(t) of the law (dashed: ±the τ bound)"
SIMULATE = "simulate the closed loop"


def test_the_sine_reference_has_its_derivatives():
    """q̇_d and q̈_d are the derivatives of q_d (central differences)."""
    ref = sine_reference(np.array([0.1, -0.4]), 0.3, 2.5)
    h = 1e-5
    for t in np.linspace(0.0, 3.0, 7):
        np.testing.assert_allclose(ref.dq(t), (ref.q(t + h) - ref.q(t - h)) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(ref.ddq(t), (ref.dq(t + h) - ref.dq(t - h)) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(ref.q(0.0), [0.1, -0.4])


def test_the_exciting_reference_has_its_derivatives_and_a_rhythm_per_joint():
    """q̇_d and q̈_d of the sum of sines are its derivatives (central differences); no two joints move alike."""
    ref = exciting_reference(np.array([0.1, -0.4, 0.2]), 0.8, 1.3)
    h = 1e-5
    for t in np.linspace(0.0, 4.0, 9):
        np.testing.assert_allclose(ref.dq(t), (ref.q(t + h) - ref.q(t - h)) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(ref.ddq(t), (ref.dq(t + h) - ref.dq(t - h)) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(ref.q(0.0), [0.1, -0.4, 0.2])
    swings = np.array([ref.q(t) for t in np.linspace(0.0, 20.0, 2001)]) - ref.q(0.0)
    assert np.abs(np.corrcoef(swings.T) - np.eye(3)).max() < 0.9  # each joint its own motion


def joint_values(c: ViserClient, d) -> np.ndarray:
    return np.array([c.value(f"q{i} ({'rad' if k == 'R' else 'm'})") for i, k in enumerate(d.joint_types, 1)])


CASES = [
    # robot, law, the sine or the set point, the mass the model gets wrong and by what factor
    ("3R", "computed torque", True, "m3", 1.6),
    ("PRP", "PD + gravity compensation", False, "m2", 1.0),
    ("2R", "passivity (Slotine–Li)", True, "m2", 0.7),
    ("3R", "PD + feedforward", True, "m1", 1.0),
    ("PRP", "PD + constant gravity compensation g(q_d)", False, "m3", 1.3),
]
# each law as the engine builds it: (model, q_d(t), first gain, second gain, q(0)) -> Law
ENGINE = {
    "computed torque": lambda model, ref, Kp, Kd, _q0: computed_torque(model, ref, Kp, Kd),
    "PD + gravity compensation": pd_gravity,
    "passivity (Slotine–Li)": passivity,
    "PD + feedforward": pd_feedforward,
    "PD + constant gravity compensation g(q_d)": lambda m, ref, Kp, Kd, q0: pd_constant_gravity(
        m, ref.q(0.0), Kp, Kd, q0
    ),
}


@pytest.mark.parametrize(("name", "law", "sine", "mass", "factor"), CASES)
def test_the_folder_charts_the_engines_closed_loop(live_server, name, law, sine, mass, factor):
    d = robots.robot(name)
    n = d.n
    with ViserClient(f"{live_server.url}/lab/robot/{name}/", timeout=60) as c:
        c.wait_for_gui(SIMULATE)
        c.set_value("law", law)
        first = "Λ" if law.startswith("passivity") else "Kp"
        kp_unit = {"computed torque": "1/s²", "passivity (Slotine–Li)": "1/s"}.get(
            law, "N m/rad" if d.joint_types[0] == "R" else "N/m"
        )
        kd_unit = (
            "1/s" if law == "computed torque" else ("N m s/rad" if d.joint_types[-1] == "R" else "N s/m")
        )
        # the units follow the law; the last gain's label is sent after every gain's new value
        c.wait_until(lambda: labels(c, f"{first},1") == [f"{first},1 ({kp_unit})"])
        c.wait_until(lambda: labels(c, f"Kd,{n} ") == [f"Kd,{n} ({kd_unit})"])
        time.sleep(SETTLE)  # a switch between laws of the same units moves no gain, yet its callback runs
        Kp, Kd = np.linspace(20.0, 40.0, n), np.linspace(9.0, 14.0, n)
        for i in range(n):
            c.set_value(labels(c, f"{first},{i + 1} ")[0], float(Kp[i]))
            c.set_value(labels(c, f"Kd,{i + 1} ")[0], float(Kd[i]))
        if sine:
            c.set_value("reference", "sine: q_d(t) = q + A sin(ω t)")
        amplitude, omega = 0.25, 1.5
        c.set_value(labels(c, "A, sine amplitude")[0], amplitude)
        c.set_value("ω, sine frequency (rad/s)", omega)
        e0 = 0.15
        c.set_value(labels(c, "e(0), each joint")[0], e0)
        c.set_value("model error on", mass)
        c.set_value("factor on that mass in the model", factor)
        T = 3.0
        c.set_value("T, closed loop (s)", T)
        time.sleep(SETTLE)
        c.click(SIMULATE)
        e_data = c.wait_until(lambda: series(c, E_CHART), timeout=120)
        tau_data = c.wait_until(lambda: series(c, TAU_CHART))

        # the engine, called here on the same inputs
        q_d = joint_values(c, d)
        if sine:
            a = amplitude * np.ones(n)
            ref = Reference(
                lambda t: q_d + a * math.sin(omega * t),
                lambda t: a * omega * math.cos(omega * t),
                lambda t: -a * omega**2 * math.sin(omega * t),
            )
        else:
            ref = constant_reference(q_d)
        q0 = ref.q(0.0) - e0
        robot = plant(d)
        model = plant(d, {mass: factor * d.values[mass]})
        K_P, K_D = gain_matrix(Kp, n, "Kp"), gain_matrix(Kd, n, "Kd")
        control = ENGINE[law](model, ref, K_P, K_D, q0)
        samples = len(e_data[0])
        out = simulate(robot, control, q0, None, T, samples)
        e = np.array([ref.q(t) for t in out.t]) - out.q

        assert len(e_data) == len(tau_data) - 2 == n + 2  # t, the joints, (the bounds,) the shading
        np.testing.assert_allclose(e_data[0], out.t)
        np.testing.assert_allclose(tau_data[0], out.t)
        np.testing.assert_allclose(np.array(e_data[1 : n + 1]).T, e, rtol=1e-6, atol=1e-8)
        scale = np.abs(out.tau).max()
        np.testing.assert_allclose(np.array(tau_data[1 : n + 1]).T, out.tau, rtol=1e-6, atol=1e-8 * scale)
        assert np.all(np.isnan(tau_data[n + 1])) and np.all(np.isnan(tau_data[n + 2]))  # no bound: none drawn
        assert drawable(chart(c, TAU_CHART))  # and the torques still are
        np.testing.assert_allclose(e_data[1 : n + 1][0][0], e0, atol=1e-12)  # it starts at e(0)
        assert np.ptp(out.q, axis=0).max() > 0.05  # the robot moves: not a chart of a robot at rest
        # the readouts: |e(T)| and max |τi|, as the engine's numbers say
        unit = "rad" if set(d.joint_types) == {"R"} else "rad or m"
        c.wait_for_text("control-error", fmt(float(np.linalg.norm(e[-1])), unit))
        largest = np.abs(out.tau).max(axis=0)
        for v in largest:
            c.wait_for_text("control-max-tau", fmt(v))

        # the played loop moves the robot: paused, scrubbed to half, the robot stands at q there
        played_on_the_robot(c, d, "t, control (s)", out.t, out.q, E_CHART)
    assert "Traceback" not in live_server.new_log()


def test_a_loop_too_stiff_is_the_engines_message_and_the_folder_works_on(live_server):
    with ViserClient(f"{live_server.url}/lab/robot/2R/", timeout=60) as c:
        c.wait_for_gui(SIMULATE)
        c.set_value("law", "computed torque")
        c.wait_until(lambda: labels(c, "Kd,1") == ["Kd,1 (1/s)"])
        c.wait_until(
            lambda: c.value("Kd,1 (1/s)") == 10.0
        )  # the law's own default: 20 N m s/rad is not 20 1/s
        c.set_value("Kd,1 (1/s)", 9000.0)  # a 9000 1/s pole: millions of steps over T
        c.set_value("T, closed loop (s)", 10.0)
        time.sleep(SETTLE)
        c.click(SIMULATE)
        c.wait_until(lambda: "⚠ gains: the closed loop is too stiff" in c.text_containing("too stiff"))
        assert series(c, E_CHART) is None and series(c, TAU_CHART) is None  # nothing left charted
        # a gain out of its range (a crafted message) names its field
        c.set_value("Kd,1 (1/s)", -3.0)
        time.sleep(SETTLE)
        c.click(SIMULATE)
        c.wait_until(lambda: "⚠ Kd[0]: a number in" in c.text_containing("Kd[0]"))
        # a regulator asked to track a sine names the reference
        c.set_value("Kd,1 (1/s)", 10.0)
        c.set_value("law", "PD + constant gravity compensation g(q_d)")
        c.wait_until(lambda: c.value("Kd,1 (N m s/rad)") == 20.0)
        c.set_value("reference", "sine: q_d(t) = q + A sin(ω t)")
        time.sleep(SETTLE)
        c.click(SIMULATE)
        c.wait_until(lambda: "⚠ reference: PD + constant gravity" in c.text_containing("⚠ reference"))
        c.set_value("law", "computed torque")
        c.wait_until(lambda: c.value("Kd,1 (1/s)") == 10.0)
        # a gain the loop can take: simulated and charted, with the bound drawn
        c.set_value("Kd,1 (1/s)", 10.0)
        c.set_value(labels(c, "τ bound drawn")[0], 50.0)
        time.sleep(SETTLE)
        c.click(SIMULATE)
        tau = c.wait_until(lambda: series(c, TAU_CHART), timeout=120)
        np.testing.assert_allclose(tau[3], 50.0)
        np.testing.assert_allclose(tau[4], -50.0)
        assert c.wait_until(lambda: c.text_containing("control-error"))
        # reset: the folder's inputs back to their defaults, nothing charted
        c.click("reset the control folder")
        c.wait_until(lambda: series(c, E_CHART) is None)
        c.wait_until(lambda: c.value("law") == "PD + gravity compensation")
        c.wait_until(lambda: c.value("T, closed loop (s)") == 5.0)
        assert c.value("Kd,1 (N m s/rad)") == 20.0
    assert "Traceback" not in live_server.new_log()


A_CHART = "â(t), the adaptive law's estimates of a (dashed: the true a)"
EXCITING = "exciting: q_d(t) = q + A/2 (sin ω₁ t + sin ω₂ t), ω's per joint"
SET_POINT = "set point: q_d = the joint sliders' q"


def largest_relative(a_hat: np.ndarray, a: np.ndarray) -> float:
    return float(np.max(np.abs(a_hat - a) / np.abs(a)))


def fresh(now: list | None, before: list | None) -> list | None:
    """The chart's series once they differ from what it showed before (a new answer)."""
    if now is None or (before is not None and np.array_equal(now[1], before[1])):
        return None
    return now


def two_sines(q_d: np.ndarray, amplitude: float, omega: float) -> Reference:
    """The folder's exciting reference on a 2-joint robot, written out: its frequencies are
    ω (1, 2.7) on joint 1 and ω (1.7, 3.9) on joint 2."""
    w = omega * np.array([(1.0, 2.7), (1.7, 3.9)])
    h = amplitude / 2
    return Reference(
        lambda t: q_d + h * (np.sin(w[:, 0] * t) + np.sin(w[:, 1] * t)),
        lambda t: h * (w[:, 0] * np.cos(w[:, 0] * t) + w[:, 1] * np.cos(w[:, 1] * t)),
        lambda t: -h * (w[:, 0] ** 2 * np.sin(w[:, 0] * t) + w[:, 1] ** 2 * np.sin(w[:, 1] * t)),
    )


def test_the_adaptive_estimates_reach_a_under_an_exciting_reference_and_stall_at_a_set_point(live_server):
    """â(t) charted is the engine's Slotine-Li adaptive loop (its regressor, a from the robot's values,
    â(0) from the model's wrong m2); the sum of sines drives â to a, the set point leaves it short."""
    from app.robots.control import adaptive as adaptive_law

    d = robots.robot("2R")
    n, T, amplitude, omega, gamma, factor = d.n, 10.0, 1.5, 1.0, 2.0, 1.5
    with ViserClient(f"{live_server.url}/lab/robot/2R/", timeout=60) as c:
        c.wait_for_gui(SIMULATE)
        c.set_value("law", "adaptive (Slotine–Li)")
        c.wait_until(lambda: labels(c, "Λ,1") == ["Λ,1 (1/s)"])
        c.set_value(labels(c, "e(0), each joint")[0], 0.0)
        c.set_value(labels(c, "A, sine amplitude")[0], amplitude)
        c.set_value("ω, sine frequency (rad/s)", omega)
        c.set_value(labels(c, "γ, adaptive law's rate")[0], gamma)
        c.set_value("model error on", "m2")
        c.set_value("factor on that mass in the model", factor)
        c.set_value("T, closed loop (s)", T)
        q_d = joint_values(c, d)
        robot, model = plant(d), plant(d, {"m2": factor * d.values["m2"]})
        Y = adaptive_law.regressor(robots.dynamics(d), d, model.values)
        a, a0 = Y.coefficients(robot.values), Y.coefficients(model.values)
        r = len(a)
        # the names and units of a's entries label the chart
        unit = units.coefficient_units(d, robots.model(d).coefficients)
        names = [s["label"] for s in chart(c, A_CHART)["series"]][1 : 2 * r + 1]
        assert names == [f"â{k} ({unit[k - 1]})" for k in range(1, r + 1)] + [
            f"a{k} ({unit[k - 1]})" for k in range(1, r + 1)
        ]
        assert all(unit)  # every entry of a has its unit
        legend = c.text_containing("minimal coefficients")
        assert all(escape(str(e)) in legend for e in robots.model(d).coefficients)
        errors = {}
        for kind in (EXCITING, SET_POINT):
            c.set_value("reference", kind)
            time.sleep(SETTLE)
            previous = series(c, A_CHART)
            c.click(SIMULATE)
            data = c.wait_until(lambda previous=previous: fresh(series(c, A_CHART), previous), timeout=120)
            ref = two_sines(q_d, amplitude, omega) if kind == EXCITING else constant_reference(q_d)
            law = adaptive_law.adaptive(
                model, Y, ref, 5.0 * np.eye(n), 20.0 * np.eye(n), np.eye(r) / gamma, a0, ref.q(0.0)
            )
            out = simulate(robot, law, ref.q(0.0), None, T, len(data[0]))
            np.testing.assert_allclose(data[0], out.t)
            np.testing.assert_allclose(np.array(data[1 : r + 1]).T, out.z, rtol=1e-6, atol=1e-8)
            np.testing.assert_allclose(np.array(data[r + 1 : 2 * r + 1]).T, np.tile(a, (len(out.t), 1)))
            np.testing.assert_allclose(out.z[0], a0)  # the estimates start at the model's values
            errors[kind] = (largest_relative(out.z[0], a), largest_relative(out.z[-1], a))
            percent = f"<span id='control-estimates'>{fmt(100 * errors[kind][1])} %</span>"
            c.wait_until(lambda percent=percent: c.text_containing(percent))
        start, end = errors[EXCITING]
        assert end < 0.25 * start  # persistently exciting: â tends to a
        start, end = errors[SET_POINT]
        assert end > 0.6 * start  # a set point excites too little: â stalls short of a
        # another law: the estimates' chart goes
        c.set_value("law", "computed torque")
        c.wait_until(lambda: labels(c, "Kp,1") == ["Kp,1 (1/s²)"])
        time.sleep(SETTLE)
        c.click(SIMULATE)
        c.wait_until(lambda: series(c, A_CHART) is None, timeout=120)
    assert "Traceback" not in live_server.new_log()


LEARNING = "PD + iterative gravity learning"
ERRORS_CHART = "‖q_d − q_i‖ per iteration i, the learning's steady-state error"
FEEDFORWARD_CHART = "u_i per iteration i, the learned feedforward (dashed: g(q_d))"
Q_CHART = "q(t) converging to q_d"


def test_the_regulation_folder_learns_gravity_as_the_engine_does(live_server):
    """The iterations charted are the engine's iterative_learning for the same gains, γ and start: ‖q_d − q_i‖
    contracts by the engine's ratio and u_i reaches g(q_d); the verdict follows λ_min(K_P) > α, γ ≥ 2."""
    d = robots.robot("2R")
    n = d.n
    gamma, iterations, duration = 2.0, 4, 2.0
    with ViserClient(f"{live_server.url}/lab/robot/2R/", timeout=60) as c:
        c.wait_for_gui("regulation law")
        c.set_value("regulation law", LEARNING)
        c.set_value("γ, learning: the gain γ K_P (no unit)", gamma)
        c.set_value("iterations, learning (count)", iterations)
        c.set_value("duration of the regulation (s)", duration)
        time.sleep(SETTLE)
        c.click("simulate")
        errors = c.wait_until(lambda: series(c, ERRORS_CHART), timeout=120)
        feedforward = c.wait_until(lambda: series(c, FEEDFORWARD_CHART))
        motion = c.wait_until(lambda: series(c, Q_CHART))

        q_d = np.array([c.value(label) for label in labels(c, "q_d,")])
        KP = np.array([c.value(label) for label in labels(c, "KP,")])
        KD = np.array([c.value(label) for label in labels(c, "KD,")])
        q0 = joint_values(c, d)
        p = plant(d)
        alpha = gravity_bound(d, [None] * n).alpha
        samples = len(motion[0])
        out = regulation.iterative_learning(
            p, np.diag(KP), np.diag(KD), gamma, q_d, q0, iterations, duration, samples, alpha
        )
        its = out.iterations
        np.testing.assert_allclose(errors[0], np.arange(1, iterations + 1))
        np.testing.assert_allclose(errors[1], [it.error for it in its], rtol=1e-6, atol=1e-12)
        np.testing.assert_allclose(np.array(feedforward[1 : n + 1]).T, [it.u for it in its], rtol=1e-6)
        g = p.g(q_d)
        np.testing.assert_allclose(np.array(feedforward[n + 1 : 2 * n + 1]).T, np.tile(g, (iterations, 1)))
        # the motion is the last iteration's, from its own start
        np.testing.assert_allclose(motion[0], out.loop.t[-samples:] - out.loop.t[-samples])
        np.testing.assert_allclose(np.array(motion[1 : n + 1]).T, out.loop.q[-samples:], rtol=1e-6, atol=1e-9)
        # what the proof guarantees: each error at most the ratio times the one before, u_i to g(q_d)
        assert np.isfinite(out.ratio) and out.ratio < 1
        e = [it.error for it in its]
        assert all(b <= out.ratio * a + 1e-9 for a, b in zip(e, e[1:], strict=False))
        assert np.abs(its[-1].u - g).max() < np.abs(its[0].u - g).max()
        lam = float(KP.min())
        assert lam > alpha
        c.wait_until(lambda: c.text_containing("learning-condition"))
        shown = c.text_containing("learning-condition")
        assert fmt(lam, "N m/rad") in shown and fmt(alpha, "N m/rad") in shown
        assert "<span id='learning-condition'>holds</span>" in shown
        assert fmt(out.ratio) in shown

        # γ below 2: the condition fails, whatever the gains
        c.set_value("γ, learning: the gain γ K_P (no unit)", 1.0)
        c.set_value("iterations, learning (count)", 2)
        time.sleep(SETTLE)
        c.click("simulate")
        c.wait_until(lambda: "<span id='learning-condition'>fails</span>" in c.text_containing("learning-"))
        # iterations beyond the route's bound (a crafted message): the folder's note names the field
        c.set_value("iterations, learning (count)", 21)
        time.sleep(SETTLE)
        c.click("simulate")
        c.wait_until(lambda: "⚠ iterations: numbers in [1, 20]" in c.text_containing("⚠ iterations"))
        assert series(c, ERRORS_CHART) is None
        # back to PD + gravity compensation: the iteration charts go
        c.set_value("regulation law", "PD + gravity compensation g(q)")
        time.sleep(SETTLE)
        c.click("simulate")
        c.wait_until(lambda: c.text_containing("regulation-error"))
        c.wait_until(lambda: series(c, ERRORS_CHART) is None)
        # the folder's reset: every input back to what it opened with, no answer shown
        c.set_value("regulation law", LEARNING)
        c.set_value(labels(c, "KP,")[0], 150.0)
        c.set_value("iterations, learning (count)", 3)  # a chart of more points than its placeholder's 2
        time.sleep(SETTLE)
        c.click("simulate")
        c.wait_until(lambda: series(c, ERRORS_CHART), timeout=120)
        c.click("reset the regulation folder")
        c.wait_until(lambda: series(c, Q_CHART) is None and series(c, ERRORS_CHART) is None)
        assert c.value("regulation law") == "PD + gravity compensation g(q)"
        assert [c.value(label) for label in labels(c, "KP,")] == [100.0] * n
        assert c.value("γ, learning: the gain γ K_P (no unit)") == 2.0
        assert c.value("iterations, learning (count)") == 6
        assert c.value("duration of the regulation (s)") == 5.0
        assert not c.text_containing("learning-condition") and not c.text_containing("regulation-error")
    assert "Traceback" not in live_server.new_log()
