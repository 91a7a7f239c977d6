"""companion.handback: which exits hand a mode back (the sending is end to end, in
test_e2e_vehicle_setup.py)."""

from __future__ import annotations

import pytest

from companion.config import HandbackConfig
from companion.handback import NO_HANDBACK, hand_back
from companion.outcome import EXIT_EMERGENCY, EXIT_ENVELOPE, EXIT_MODE_CHANGED


@pytest.mark.parametrize("code", [EXIT_EMERGENCY, EXIT_MODE_CHANGED, EXIT_ENVELOPE])
def test_exits_whose_mode_stands_send_nothing(code):
    out = hand_back(None, 5, code, HandbackConfig())  # None: no link may be touched
    assert out == {"found": "FBWA", "setting": "found", "mode": None, "sent": False,
                   "confirmed": False, "why": NO_HANDBACK[code]}  # fmt: skip


def test_none_leaves_manual_and_says_so():
    out = hand_back(None, 10, 0, HandbackConfig(mode="none"))
    assert out["found"] == "AUTO" and not out["sent"] and "left in MANUAL" in out["why"]
