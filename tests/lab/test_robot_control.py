"""The lab's Control folder: its charts are the engine's closed loop for the same inputs, a loop too
stiff to simulate is the engine's message (and the folder works on), and the played loop moves the robot.

A real server process and a real websocket client (tests.viser_client): the charts' data is read off
the wire as a browser would receive it, and compared with app.robots.control's simulate called here on
the same robot, law, reference and model error, built from the engine's own pieces.
"""

import math
import time

import numpy as np
import pytest

from app import robots
from app.lab.controls import fmt
from app.lab.robot_control import sine_reference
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
from tests.lab.test_robot_lab_exercises import SETTLE, labels, played_on_the_robot, series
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
        np.testing.assert_allclose(e_data[1 : n + 1][0][0], e0, atol=1e-12)  # it starts at e(0)
        assert np.ptp(out.q, axis=0).max() > 0.05  # the robot moves: not a chart of a robot at rest
        # the readouts: |e(T)| and max |τi|, as the engine's numbers say
        unit = "rad" if set(d.joint_types) == {"R"} else "rad or m"
        assert fmt(float(np.linalg.norm(e[-1])), unit) in c.text_containing("control-error")
        largest = np.abs(out.tau).max(axis=0)
        assert all(fmt(v) in c.text_containing("control-max-tau") for v in largest)

        # the played loop moves the robot: paused, scrubbed to half, the robot stands at q there
        played_on_the_robot(c, d, "t, control (s)", out.t, out.q, E_CHART)
    assert "Traceback" not in live_server.log()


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
    assert "Traceback" not in live_server.log()
