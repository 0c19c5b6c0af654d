"""Shareable robot links: a description survives the trip through a URL token, and bad tokens are refused."""

import base64
import json
import zlib

import pytest

from app import robots
from app.robots import share


def _token_of(raw: bytes) -> str:
    return base64.urlsafe_b64encode(zlib.compress(raw)).rstrip(b"=").decode()


@pytest.mark.parametrize("name", list(robots.PRESETS))
def test_every_preset_round_trips_to_the_same_robot(name):
    d = robots.robot(name)
    token = share.encode(d)
    assert len(token) < 1000
    back = share.decode(token)
    assert back.key == d.key and back.values == d.values and back.source == d.source


def test_the_token_is_url_safe_and_compressed():
    d = robots.robot("4R")
    token = share.encode(d)
    assert share._TOKEN.match(token)
    assert len(token) < len(json.dumps(d.source))


@pytest.mark.parametrize(
    ("token", "says"),
    [
        ("", "required"),
        ("not a token!", "only letters"),
        ("A" * (share.MAX_TOKEN_CHARS + 1), "at most"),
        ("eJzLSM3JyQcABiwCFQ", "damaged"),  # truncated zlib stream
        ("abc", "damaged"),
        (_token_of(b"[1, 2, 3]"), "no description object"),
        (_token_of(b"{" * 5000), "damaged"),
        (_token_of(b'{"joints": [' + b" " * 40000 + b"]}"), "inflated"),  # a small zip bomb
    ],
)
def test_bad_tokens_name_the_field_d(token, says):
    with pytest.raises(robots.DescriptionError) as error:
        share.decode(token)
    assert error.value.field == "d" and says in error.value.rule


def test_a_token_that_is_not_a_robot_names_the_description_field():
    data = robots.preset("2R")
    data["links"][1]["mass"] = -1
    with pytest.raises(robots.DescriptionError) as error:
        share.decode(_token_of(json.dumps(data).encode()))
    assert error.value.field == "links[1].mass"
