"""The compiled robot (app.robots.numeric) keeps its promised shapes: the state axis first."""

import numpy as np
import pytest

from app import robots


@pytest.mark.parametrize("name", ["PP", "PPR", "rp-2024-09-19"])
def test_a_batch_of_states_gives_one_result_per_state(name: str):
    """Entries constant in the state (the gantry's M, g and c = 0) must still be broadcast per state."""
    d = robots.robot(name)
    cr = robots.compiled(d)
    q = np.linspace(-1, 1, 5 * d.n).reshape(5, d.n)
    assert cr.M(q, d.values).shape == (5, d.n, d.n)
    assert cr.c(q, q, d.values).shape == (5, d.n)
    assert cr.g(q, d.values).shape == (5, d.n)
    assert cr.tau(q, q, q, d.values).shape == (5, d.n)
    assert cr.Y(q, q, q, d.values).shape == (5, d.n, cr.r)
    assert cr.tool(q, d.values).shape == (5, 3)
    one = cr.M(q[2], d.values)
    assert one.shape == (d.n, d.n)
    np.testing.assert_allclose(cr.M(q, d.values)[2], one, rtol=1e-13, atol=1e-13)  # one state: floats
