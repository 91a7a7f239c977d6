"""The companion's config: YAML booleans for on/off settings, the hand-back section."""

from __future__ import annotations

import pytest

from common.errors import ConfigError
from companion.config import HandbackConfig, load_companion_config


@pytest.mark.parametrize("text, want", [("protect: off", "off"), ("protect: on", "on"),
                                        ("protect: false", "off"), ("protect: yes", "on"),
                                        ("protect: 'auto'", "auto")])  # fmt: skip
def test_envelope_protect_takes_yaml_booleans(tmp_path, text, want):
    """YAML 1.1 reads an unquoted on/off (true/false, yes/no) as a boolean (issue 21)."""
    p = tmp_path / "c.yaml"
    p.write_text(f"envelope: {{{text}}}\n")
    assert load_companion_config(p).envelope.protect == want


def test_envelope_protect_still_rejects_other_values(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("envelope: {protect: sometimes}\n")
    with pytest.raises(ConfigError, match="envelope.protect.*'sometimes'"):
        load_companion_config(p)


def test_handback_modes(tmp_path):
    assert load_companion_config(None).handback == HandbackConfig("found", 3.0)
    p = tmp_path / "c.yaml"
    p.write_text("handback: {mode: RTL}\n")
    assert load_companion_config(p).handback.mode == "RTL"
    p.write_text("handback: {mode: HOVER}\n")
    with pytest.raises(ConfigError, match="handback.mode 'HOVER' is not found, none or"):
        load_companion_config(p)


def test_constant_throttle_and_a_vehicle_fitted_hold_exclude_each_other(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("throttle: 0.5\nairspeed_hold: {from_vehicle: true}\n")
    with pytest.raises(ConfigError, match="both set"):
        load_companion_config(p)
