"""Collision detection on the lab's robot: a push on one link during the Control folder's closed loop,
seen by the generalized-momentum residual r(t) against a threshold.

The sub-folder reads the link pushed, the force F (frame 0, N), when and how long it acts, the
residual's gain K_O and the threshold; the loop is the Control folder's (its law, gains, reference,
model error and T). The engine simulates the loop with the push mapped by Jᵀ F and the residual
integrated alongside on the controller's model (app.robots.control.residual); the force is drawn in
the 3D scene as an arrow at its point while it acts. Nothing here computes physics.
"""

from dataclasses import dataclass

import numpy as np
import viser

from app.lab.controls import all_finite, fmt
from app.lab.latest_solve import note
from app.lab.panels import Motion
from app.lab.robot_control import SERIES_COLORS, Request, closed_loop, samples_for
from app.lab.robot_playback import Playback
from app.lab.shown_answer import ShownAnswer
from app.robots import units
from app.robots.control.loop import simulate
from app.robots.control.residual import Detection, Push, detect, residuals
from app.robots.field_error import FieldError
from app.robots.redundancy.kinematics import chain, point

ARROW_COLOR = (220, 40, 40)
THRESHOLD_COLOR = "#888888"
ENERGY_GAIN = 10.0  # 1/s: the energy residual is integrated beside r (the engine's observer has both)


@dataclass(frozen=True)
class PushRequest:
    """One press of "simulate the push": the Control folder's loop, the push and the residual's inputs."""

    loop: Request
    link: int
    force: np.ndarray
    t0: float
    duration: float
    K_O: float
    threshold: float


@dataclass(frozen=True)
class Pushed:
    """The loop under the push: t, q, r (the momentum residual), τ_ext = Jᵀ F, the push's point, detection."""

    t: np.ndarray
    q: np.ndarray
    r: np.ndarray
    tau_ext: np.ndarray
    at: np.ndarray  # (N, 3): where the force acts, frame 0
    force: np.ndarray  # (3,) N, frame 0
    on: np.ndarray  # (N,): whether it acts
    detection: Detection


def pushed(r: PushRequest) -> Pushed:
    """The engine's loop with the push and the residual (in an admitted job)."""
    base = r.loop
    loop = closed_loop(base)
    n = base.d.n
    c = chain(base.d)
    offset = np.zeros(3)  # frame `link`'s origin: the far end of the link
    push = Push(r.link, offset, r.force, r.t0, r.duration)
    observer = residuals(loop.model, r.K_O * np.eye(n), ENERGY_GAIN, loop.q0, np.zeros(n))
    out = simulate(
        loop.robot,
        loop.law,
        loop.q0,
        None,
        base.T,
        samples_for(base.T),
        external=push.external(c),
        observer=observer.observer(),
        breaks=push.breaks,
    )
    res, sigma = observer.of(out)
    if not all_finite(out.q, res, out.tau_ext):
        raise FieldError("gains", "the simulation left the finite numbers (gains too large?)")
    at = np.array([point(c, q, r.link, offset).p for q in out.q])
    on = np.array([push.on(t) for t in out.t])
    detection = detect(out.t, res, sigma, [r.threshold] * n, np.inf, push.breaks)
    return Pushed(out.t, out.q, res, out.tau_ext, at, r.force, on, detection)


class Collision(ShownAnswer):
    """The collision sub-folder of one tab's Control folder."""

    def __init__(self, control, lab, gui: viser.GuiApi):
        ShownAnswer.__init__(self, lab, pushed)
        self.control = control
        kinds = self.kinds
        n = len(kinds)
        self.force_units = [units.force_unit(k) for k in kinds]
        either = " or ".join(sorted(set(self.force_units)))
        with gui.add_folder("Collision: a push on a link", expand_by_default=False):
            gui.add_html(
                "<div style='font-size:0.85em'>The Control folder's loop, with a force F (frame 0) on the "
                "end of one link for a while; the residual r = K<sub>O</sub>(p − ∫(τ + Cᵀq̇ − g + r) dt), "
                "p = M q̇, on the controller's model, follows τ<sub>ext</sub> = Jᵀ F at first order.</div>"
            )
            links = tuple(str(i) for i in range(1, n + 1))
            self.link = self.keep(gui.add_dropdown("pushed link", links, initial_value=links[-1]))
            default = np.zeros(3)
            normal = getattr(chain(lab.d), "normal", None)
            default[1 if normal != 1 else 0] = 20.0  # in the plane of a planar robot
            self.F = [
                self.keep(gui.add_slider(f"F{axis} (N)", -200.0, 200.0, 0.5, float(default[i])))
                for i, axis in enumerate("xyz")
            ]
            self.t0 = self.keep(gui.add_slider("push starts at (s)", 0.0, 20.0, 0.05, 1.0))
            self.duration = self.keep(gui.add_slider("push lasts (s)", 0.01, 20.0, 0.01, 0.5))
            self.K_O = self.keep(gui.add_slider("K_O, residual gain (1/s)", 0.1, 500.0, 0.1, 20.0))
            self.threshold = self.keep(
                gui.add_slider(f"threshold on |r_j| ({either})", 0.0, 100.0, 0.05, 1.0)
            )
            gui.add_button("simulate the push").on_click(lambda _e: self.solves.request(self._request))
            self.out = gui.add_html("")
            self.playback = Playback(lab, gui, "t, collision (s)", self._readout)
            self.r_chart = self.playback.chart(
                "r(t), the momentum residual (dashed: ±threshold)",
                [(f"r{i + 1} ({self.force_units[i]})", _color(i)) for i in range(n)]
                + [("+threshold", THRESHOLD_COLOR), ("−threshold", THRESHOLD_COLOR)],
                dashed=(n, n + 1),
            )
            self.ext_chart = self.playback.chart(
                "τ_ext(t) = Jᵀ F, what r follows",
                [(f"τext,{i + 1} ({self.force_units[i]})", _color(i)) for i in range(n)],
            )
        self.playback.on_show = self._arrow_at
        self.arrow = None
        self.drawn_at: np.ndarray | None = None  # the q the arrow was drawn for
        self.playbacks = [self.playback]

    # -- inputs
    def _request(self) -> PushRequest:
        number = self.control.number
        link = self.link.value
        if link not in [str(i) for i in range(1, len(self.kinds) + 1)]:
            raise FieldError("link", f"a link from 1 to {len(self.kinds)}")
        loop, t0 = self.control.request(), number(self.t0, "push start")
        if t0 >= loop.T:  # a push the loop ends before would read as one the residual misses
            raise FieldError(
                "push start", f"must be before T = {fmt(loop.T, 's')}, when the Control folder's loop ends"
            )
        return PushRequest(
            loop,
            int(link),
            np.array([number(h, f"F[{i}]") for i, h in enumerate(self.F)]),
            t0,
            number(self.duration, "push duration"),
            number(self.K_O, "K_O"),
            number(self.threshold, "threshold"),
        )

    def posed(self) -> None:
        """The arrow goes once the robot stands elsewhere than where it was drawn (another folder's
        motion, the lab's own, a slider): a push drawn on a robot it does not act on would mislead.
        Played or scrubbed again, this folder's motion draws it back."""
        drawing = self.lab.drawing
        if self.drawn_at is None or drawing is None:
            return
        if drawing.pose is None or not np.array_equal(drawing.pose, self.drawn_at):
            self._hide_arrow()

    # -- under the tab's lock, for the newest request only
    def _refused(self, text: str) -> None:
        super()._refused(text)
        self._hide_arrow()

    def _answered(self, request: PushRequest, r: Pushed) -> None:
        self.result = r
        ones = np.ones(len(r.t))
        h = request.threshold
        self.r_chart.set_data(r.t, [*r.r.T, h * ones, -h * ones], 0.0)
        self.ext_chart.set_data(r.t, list(r.tau_ext.T), 0.0)
        self.playback.load(Motion(r.t, r.q))
        found = r.detection
        if found.time is None:
            verdict = f"no |r_j| reaches the threshold {fmt(h)}: the push is not detected"
        elif found.time < request.t0:
            verdict = (
                f"a false alarm: |r_j| reaches the threshold {fmt(h)} at t = "
                f"<span id='collision-detected'>{fmt(found.time, 's')}</span>, before the push "
                f"(from {fmt(request.t0, 's')}): r is not 0 without a push where the model is wrong or the "
                "threshold is at its noise"
            )
        else:
            joints = ", ".join(f"r{j}" for j in found.detected)
            verdict = (
                f"detected at t = <span id='collision-detected'>{fmt(found.time, 's')}</span> "
                f"(push from {fmt(request.t0, 's')}) by {joints}: the push is on link "
                f"{found.link_at_least} or one further out"
            )
        early = found.time is not None and found.time < request.t0
        self.out.content = note(verdict + f"; pushed: link {request.link}", warn=early)

    def _readout(self, k: int) -> str:
        r = self.result
        return "r = (" + ", ".join(fmt(v, u) for v, u in zip(r.r[k], self.force_units, strict=True)) + ")"

    # -- the arrow, at the played time
    def _arrow_at(self, k: int) -> None:
        r = self.result
        if r is None or self.lab.drawing is None:
            return
        if not r.on[k]:
            self._hide_arrow()
            return
        self.drawn_at = np.array(r.q[k], dtype=float)
        force = r.force
        length = 0.35 * self.lab.reach
        tail = r.at[k] - length * force / max(np.linalg.norm(force), 1e-12)
        points = np.array([[tail, r.at[k]]])
        if self.arrow is None:
            self.arrow = self.lab.client.scene.add_arrows(
                "/robot/push",
                points,
                ARROW_COLOR,
                shaft_radius=0.012 * self.lab.reach,
                head_radius=0.035 * self.lab.reach,
                head_length=0.08 * self.lab.reach,
            )
        else:
            self.arrow.points = points
            self.arrow.visible = True

    def _hide_arrow(self) -> None:
        self.drawn_at = None
        if self.arrow is not None and self.arrow.visible:
            self.arrow.visible = False


def _color(i: int) -> str:
    return SERIES_COLORS[i % len(SERIES_COLORS)]
