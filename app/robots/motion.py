"""A joint trajectory to play in the lab: each joint a smooth periodic motion around a centre."""

import numpy as np


def periodic_motion(center, amplitude, period: float, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q_i(t) = center_i + A_i sin(2 pi i t / T), with its velocity and acceleration.

    Joint i runs at the i-th harmonic of 1/T, so the whole motion repeats with period T and
    the joints do not move in lockstep; at t = 0 the robot stands at the centre. Shapes: t (N,),
    center and amplitude (n,), each result (N, n).
    """
    center = np.asarray(center, dtype=float)
    amplitude = np.asarray(amplitude, dtype=float)
    t = np.asarray(t, dtype=float)[:, None]
    omega = 2 * np.pi * np.arange(1, len(center) + 1) / float(period)
    phase = omega * t
    q = center + amplitude * np.sin(phase)
    dq = amplitude * omega * np.cos(phase)
    ddq = -amplitude * omega**2 * np.sin(phase)
    return q, dq, ddq
