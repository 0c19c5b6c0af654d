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


# The schema states every cross-field rule JSON Schema can say (n x n M with na <= n - 1 and len(c) = na,
# duration / dt in bands, I1 + I2 + m1 dc1^2 > 0, each exercise's quantity names), so a schema-valid
# request must be accepted (no ST202), except on routes whose remaining rules no JSON Schema can say:
# M symmetric positive definite, the checker's grammar (also in a robot's DH fields), joint counts that
# depend on the robot named, and Ex. 4's floating-point overflow at extreme but valid gains
# (tests/test_api.py and tests/test_robots_api.py check each of those 422s).
RULES_BEYOND_JSON_SCHEMA = {
    "/api/ex3/optimal-velocity/general",
    "/api/check",
    "/api/ex4/control-torque",
    SIMULATION,
    "/api/robots/model",
    "/api/robots/dynamics",
    "/api/robots/share",
    # the exercise types on any robot: one entry per joint of the robot named, expressions in the
    # checker's grammar, na <= n - 1, and floating-point limits (T = 5e-324) no schema can state
    "/api/robots/momentum-integral",
    "/api/robots/optimal-velocity",
    "/api/robots/min-time",
    "/api/robots/equilibria",
    "/api/robots/pd-gravity",
    # a variant's quantity names depend on its seed; seed lists must increase and stay within 200
    "/api/variants/{template}/{seed}/grade",
    "/api/export/moodle",
    "/api/export/prairielearn",
}


def call_and_validate(case) -> None:
    if case.path in RULES_BEYOND_JSON_SCHEMA:
        case.call_and_validate(excluded_checks=[positive_data_acceptance])
    else:
        case.call_and_validate()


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
