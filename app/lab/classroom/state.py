"""The shared session's state as it travels between workers: validated, whoever sent it.

A snapshot (``Session.snapshot()``) is the exercise shown, every control's value by label and the
player's state. It crosses process boundaries (Redis) and ends up in every follower's HTML, so each
field is checked here against what the lab can show; anything else is dropped, never passed on.
"""

import math
from typing import Any

from app.lab.controls import SPEEDS
from app.lab.session import PANELS

MAX_VALUES = 64  # controls in one exercise's panel (the largest has about 20)
MAX_LABEL = 80  # characters in a control's label


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def clean_player(player: Any) -> dict | None:
    """The player's time (s, finite, >= 0), play/pause, speed (one of SPEEDS) and loop, or None."""
    if not isinstance(player, dict):
        return None
    t = _number(player.get("t"))
    return {
        "t": max(t, 0.0) if t is not None else 0.0,
        "playing": player.get("playing") is True,
        "speed": player.get("speed") if player.get("speed") in SPEEDS else "1×",
        "loop": player.get("loop") is True,
    }


def clean_snapshot(snap: Any) -> dict | None:
    """`snap` with only what the lab can show (known exercise, finite numbers, known options), or None."""
    if not isinstance(snap, dict):
        return None
    exercise = snap.get("exercise")
    if isinstance(exercise, bool) or exercise not in PANELS:
        return None
    values: dict[str, float | bool] = {}
    raw = snap.get("values")
    for label, value in list(raw.items())[:MAX_VALUES] if isinstance(raw, dict) else ():
        if not isinstance(label, str) or len(label) > MAX_LABEL:
            continue
        if isinstance(value, bool):
            values[label] = value
        elif (number := _number(value)) is not None:
            values[label] = number
    clean: dict = {"exercise": exercise, "values": values}
    player = clean_player(snap.get("player"))
    if player is not None:
        clean["player"] = player
    return clean
