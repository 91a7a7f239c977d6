"""ArduPlane's flight mode numbers (HEARTBEAT custom_mode, MAV_CMD_DO_SET_MODE param2).

One table for the bridge, which reports and switches them, and the companion, which
commands only in MANUAL.
"""

MODE_MANUAL = 0

#: ArduPlane's Mode::Number values and names.
PLANE_MODES = {
    0: "MANUAL", 1: "CIRCLE", 2: "STABILIZE", 3: "TRAINING", 4: "ACRO", 5: "FBWA", 6: "FBWB",
    7: "CRUISE", 8: "AUTOTUNE", 10: "AUTO", 11: "RTL", 12: "LOITER", 13: "TAKEOFF",
    14: "AVOID_ADSB", 15: "GUIDED", 17: "QSTABILIZE", 18: "QHOVER", 19: "QLOITER",
    20: "QLAND", 21: "QRTL", 22: "QAUTOTUNE", 23: "QACRO", 24: "THERMAL", 25: "LOITER_ALT_QLAND",
}  # fmt: skip


def mode_name(number: int) -> str:
    return PLANE_MODES.get(number, f"mode {number}")
