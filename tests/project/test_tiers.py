"""The suite's tiers (browser, live, slow) as tests/conftest.py reads them from each file."""

from pathlib import Path

import pytest

from tests.conftest import deselected_whole, file_tiers

TESTS = Path(__file__).parents[1]


def one(name: str) -> Path:
    """The test file of that name, in whichever folder of tests/ it lives."""
    return next(TESTS.rglob(name))


UNIT = "not browser and not live and not slow"


@pytest.mark.parametrize("path", sorted(TESTS.rglob("test_*_browser.py")), ids=lambda p: p.name)
def test_every_browser_file_is_a_browser_file(path: Path):
    assert "browser" in file_tiers(path)


def test_a_file_starting_a_server_is_live_and_a_pure_one_is_no_tier():
    assert file_tiers(one("test_check_live.py")) == {"live"}
    assert file_tiers(one("test_scale_out.py")) == {"live"}  # Popen of redis-server
    assert file_tiers(one("test_check_syntax.py")) == set()


def test_the_unit_tier_does_not_import_the_slow_fuzz_file_but_keeps_the_pure_ones():
    assert deselected_whole(one("test_api_fuzz.py"), UNIT)
    assert deselected_whole(one("test_lab_browser.py"), UNIT)
    assert not deselected_whole(one("test_check_syntax.py"), UNIT)
    assert not deselected_whole(one("test_api_fuzz.py"), "")


def test_a_browser_test_inside_a_live_file_is_still_collected_for_the_browser_tier():
    # tests/variants/test_variants_page.py is live as a file, and three of its tests open Chromium.
    assert not deselected_whole(one("test_variants_page.py"), "browser")
    assert deselected_whole(one("test_check_syntax.py"), "browser")
    assert not deselected_whole(one("test_check_syntax.py"), "not browser")
