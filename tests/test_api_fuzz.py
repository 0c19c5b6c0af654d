"""Schemathesis over every route of the app's own /openapi.json: no 5xx, answers conform to the schema.

Seeded so a failure reproduces; modest example counts keep it well under a minute.
"""

import schemathesis
from hypothesis import HealthCheck, seed, settings
from schemathesis.specs.openapi.checks import positive_data_acceptance

from app.main import create_app
from app.settings import Settings
from app.warmup import warm_up

warm_up()  # the lifespan does not run under the schemathesis ASGI client: derive the model now
app = create_app(Settings(lab=False))
schema = schemathesis.openapi.from_asgi("/openapi.json", app)
SIMULATION = "/api/ex4/simulate"


def call_and_validate(case) -> None:
    # Some rules span several fields and no JSON Schema can say them (na <= n - 1, duration / dt steps,
    # a regular Jacobian, M positive definite, I1 + I2 + m1 dc1^2 > 0, a known quantity name): such
    # schema-valid requests get a 422 by design (tests/test_api.py checks each), so that check is off.
    case.call_and_validate(excluded_checks=[positive_data_acceptance])


@schema.exclude(path=SIMULATION).parametrize()
@seed(20240919)
@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
def test_every_route_conforms(case):
    call_and_validate(case)


@schema.include(path=SIMULATION).parametrize()
@seed(20240919)
@settings(max_examples=15, deadline=None, suppress_health_check=list(HealthCheck))
def test_simulation_route_conforms(case):
    # Each valid run is cut to at most 0.2 s of simulated time: validating thousands of samples against
    # the schema is what costs here, and long runs are checked in tests/test_api.py. Invalid durations
    # (> 20 s, not a number) are sent as generated.
    body = case.body
    if isinstance(body, dict) and type(body.get("duration")) in (int, float) and 0 < body["duration"] <= 20:
        body["duration"] = min(body["duration"], 0.2)
    call_and_validate(case)
