"""Hypothesis strategies for robots and states in physical ranges."""

import numpy as np
from hypothesis import strategies as st

from app.exercises.rp import Robot

_pos = st.floats(0.05, 2.0)
_nonneg = st.floats(0.0, 2.0)

robots = st.builds(
    Robot,
    l1=_pos,
    l2=_nonneg,
    dc1=_nonneg,
    m1=st.floats(0.1, 10.0),
    m2=st.floats(0.1, 10.0),
    I1=st.floats(1e-3, 2.0),
    I2=_nonneg,
    g0=st.floats(0.0, 10.0),
)
angles = st.floats(-np.pi, np.pi)
lengths = st.floats(-1.5, 1.5)
rates = st.floats(-3.0, 3.0)
states = st.tuples(angles, lengths)
velocities = st.tuples(rates, rates)


def random_robot(rng: np.random.Generator) -> Robot:
    """A robot with every parameter drawn at random in a physical range."""
    return Robot(
        l1=rng.uniform(0.1, 1.5),
        l2=rng.uniform(0.0, 1.0),
        dc1=rng.uniform(0.0, 1.0),
        m1=rng.uniform(0.5, 8.0),
        m2=rng.uniform(0.5, 8.0),
        I1=rng.uniform(0.0, 1.0),
        I2=rng.uniform(0.0, 1.0),
        g0=rng.uniform(0.0, 10.0),
    )
