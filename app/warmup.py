"""Derive and compile every model and solver once, before the first request."""

import time


def warm_up() -> float:
    """Run every derivation and compilation; return the seconds it took."""
    start = time.perf_counter()
    from app import numeric
    from app.exercises import ex1, ex2, ex3, ex4, ex5
    from app.quantities import quantities

    numeric.compiled()
    numeric._inertia_vector()
    ex1._balanced_regressor()
    ex1._regressor_vectors()
    ex3._optimal_flow_is_uniform()
    for module in (ex2, ex3, ex4, ex5):
        module.derivation()
        module._compiled()
    ex4._equilibrium_fn()
    quantities()
    return time.perf_counter() - start
