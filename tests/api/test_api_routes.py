"""The JSON API's routes sit on the app's own router: only right while their routers add nothing of their own."""

import pytest
from fastapi.datastructures import DefaultPlaceholder
from fastapi.routing import APIRoute

from app.api import ROUTERS
from app.main import create_app
from app.settings import Settings


@pytest.mark.parametrize("module", ROUTERS, ids=lambda m: m.__name__)
def test_each_router_adds_nothing_an_include_would_carry(module):
    # A prefix, dependency, shared response, callback or response class set on one of these routers
    # would reach its routes only through include_router; install() adds the routes as they are.
    router = module.router
    assert router.prefix == "" and not router.dependencies and not router.responses and not router.callbacks
    assert isinstance(router.default_response_class, DefaultPlaceholder)
    assert router.include_in_schema and not router.deprecated
    assert router.routes and all(isinstance(route, APIRoute) for route in router.routes)


def test_every_api_route_is_matched_on_the_apps_router_in_the_routers_order():
    routes = create_app(Settings(lab=False)).router.routes
    expected = [route for module in ROUTERS for route in module.router.routes]
    start = routes.index(expected[0])
    assert routes[start : start + len(expected)] == expected
