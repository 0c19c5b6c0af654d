"""The exam's exercise types on the lab's robot: a folder each, computed on request by app.robots.exercises.

Each folder reads its inputs (expressions in the checker's grammar, numbers) and the lab's current
parameter values, calls one solver and shows its answer with units; a wrong input is a plain message
naming the field. Nothing here computes physics.
"""

import html

import numpy as np
import viser

from app import robots
from app.lab.controls import fmt, fmt_vector
from app.robots import units
from app.robots.exercises.equilibria import equilibria
from app.robots.exercises.min_time import min_motion_time
from app.robots.exercises.momentum import momentum_integral
from app.robots.exercises.motion import MotionError, motion
from app.robots.exercises.optimal_velocity import optimal_velocity

EXPECTED = (MotionError, robots.DescriptionError, np.linalg.LinAlgError, ValueError)


def _note(text: str, warn: bool = False) -> str:
    style = "background:#fff3cd;color:#664d03;border:1px solid #e0c36a;padding:4px 6px;" if warn else ""
    return f"<div role='status' style='font-size:0.85em;{style}'>{text}</div>"


class ExerciseTypes:
    """Momentum integral, KE-optimal velocity, minimum time and gravity equilibria for one tab's robot."""

    def __init__(self, lab, gui: viser.GuiApi):
        self.lab, d = lab, lab.d
        self.kinds = d.joint_types
        n = d.n
        center = [s.default for s in lab.q]
        with gui.add_folder("Exercise types on this robot", expand_by_default=False):
            with gui.add_folder("Momentum integral h (Ex. 2)", expand_by_default=False):
                self.q_t = [
                    gui.add_text(
                        f"q{i + 1}(t)", initial_value=f"{center[i]:g} + {0.5 if k == 'R' else 0.1}*sin(t)"
                    )
                    for i, k in enumerate(self.kinds)
                ]
                self.T_h = gui.add_number("T (s)", initial_value=2.0, min=0.01, max=1000.0, step=0.01)
                gui.add_button("compute h").on_click(lambda _e: self._run(self._momentum, self.h_out))
                self.h_out = gui.add_html("")
            with gui.add_folder("Optimal velocity q̇* (Ex. 3)", expand_by_default=False):
                self.na = gui.add_number("na (fixed momenta)", initial_value=1, min=1, max=n, step=1)
                self.c = [
                    gui.add_number(f"c{i + 1} (p{i + 1} fixed)", initial_value=1.0, step=0.01)
                    for i in range(n)
                ]
                gui.add_button("compute q̇* at the sliders' q").on_click(
                    lambda _e: self._run(self._optimal, self.v_out)
                )
                self.v_out = gui.add_html("")
            with gui.add_folder("Minimum time T* (Ex. 5)", expand_by_default=False):
                self.q_s = [
                    gui.add_text(
                        f"q{i + 1}(s)",
                        initial_value=f"{center[i]:g} + {0.5 if k == 'R' else 0.1}*(3*s^2 - 2*s^3)",
                    )
                    for i, k in enumerate(self.kinds)
                ]
                self.tau_max = [
                    gui.add_number(
                        f"τmax,{i + 1} ({units.force_unit(k)})", initial_value=100.0, min=1e-3, step=0.1
                    )
                    for i, k in enumerate(self.kinds)
                ]
                gui.add_button("compute T*").on_click(lambda _e: self._run(self._min_time, self.t_out))
                self.t_out = gui.add_html("")
            with gui.add_folder("Gravity equilibria g(q) = 0", expand_by_default=False):
                gui.add_button("find them (all joints free)").on_click(
                    lambda _e: self._run(self._equilibria, self.g_out)
                )
                self.g_out = gui.add_html("")

    def _robot(self) -> robots.Description:
        """The lab's robot at its current parameter values (validated again: they may break a rule)."""
        values = {name: s.read() for name, s in self.lab.params.items()}
        return robots.robot({**self.lab.d.source, "parameters": values})

    def _run(self, solve, out) -> None:
        out.content = _note("computing…")
        try:
            text = solve()
        except EXPECTED as error:
            text = _note("⚠ " + html.escape(str(error)), warn=True)
        except Exception as error:  # a solver bug must not crash the tab
            text = _note(f"⚠ could not be computed ({html.escape(type(error).__name__)})", warn=True)
        with self.lab.lock:
            if not self.lab.closed:
                out.content = text

    def _momentum(self) -> str:
        d = self._robot()
        q = motion(d, [str(w.value) for w in self.q_t], "t", field="q(t)")
        r = momentum_integral(d, q, float(self.T_h.value))
        h_units = ["kg m²" if k == "R" else "kg m" for k in self.kinds]
        return _note(
            f"h = ∫ M(q) q̇ dt = {fmt_vector(r.h, h_units)} (adaptive quadrature over [0, {fmt(r.t[-1], 's')}])"
        )

    def _optimal(self) -> str:
        d = self._robot()
        q = np.array([s.read() for s in self.lab.q])
        na = int(np.clip(round(float(self.na.value)), 1, d.n))
        c = [float(w.value) for w in self.c[:na]]
        p_units = ["kg m²/s" if k == "R" else "kg m/s" for k in self.kinds]
        r = optimal_velocity(d, q, na, c)
        return _note(
            f"q̇* = {fmt_vector(r.dq_star, [units.joint_unit(k, 1) for k in self.kinds])}<br>"
            f"p = M q̇* = {fmt_vector(r.momentum, p_units)}<br>T = {fmt(r.kinetic_energy, 'J')} (the least with p1..p{na} fixed)"
        )

    def _min_time(self) -> str:
        d = self._robot()
        path = motion(d, [str(w.value) for w in self.q_s], "s", field="q(s)")
        r = min_motion_time(d, path, [float(w.value) for w in self.tau_max])
        if r.T_star is None:
            return _note("⚠ " + html.escape(r.reason or "no duration satisfies the bounds"), warn=True)
        joints = ", ".join(
            f"τ{e['joint']} = {fmt(e['tau'], units.force_unit(self.kinds[e['joint'] - 1]))} at t = {fmt(e['t'], 's')}"
            for e in r.saturating
        )
        return _note(f"T* = {fmt(r.T_star, 's')}; saturating: {joints or '—'}")

    def _equilibria(self) -> str:
        d = self._robot()
        q = np.array([s.read() for s in self.lab.q])
        found = equilibria(d, q, list(range(1, d.n + 1)))
        if not found:
            return _note("no configuration found where g(q) = 0 (none, or gravity is zero everywhere)")
        rows = "<br>".join(fmt_vector(x, [units.joint_unit(k) for k in self.kinds]) for x in found[:12])
        return _note(f"g(q) = 0 at q = <br>{rows}")
