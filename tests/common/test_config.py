"""common.config: typed configs reject unknown keys and name the file and key."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import pytest

from common.config import from_dict, load_config, merge, to_dict
from common.errors import ConfigError


@dataclass(frozen=True)
class Inner:
    gain: float = 1.0
    """A gain, 1."""


@dataclass(frozen=True)
class Outer:
    name: str
    mode: Literal["a", "b"] = "a"
    inner: Inner = Inner()
    widths: tuple[int, ...] = (20, 20)
    limit_m: float | None = None

    def __post_init__(self) -> None:
        if self.inner.gain < 0:
            raise ValueError(f"inner.gain must be >= 0, got {self.inner.gain}")


def test_round_trip_and_defaults():
    cfg = from_dict(Outer, {"name": "x", "inner": {"gain": 2}, "widths": [3, 4, 5]})
    assert cfg == Outer(name="x", inner=Inner(gain=2.0), widths=(3, 4, 5))
    assert from_dict(Outer, to_dict(cfg)) == cfg


def test_unknown_key_names_file_and_key(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("name: x\ninner: {gain: 1.0, gian: 2.0}\n")
    with pytest.raises(ConfigError, match=r"c\.yaml.*unknown key 'inner\.gian'"):
        load_config(Outer, p)


@pytest.mark.parametrize(
    ("data", "pattern"),
    [
        ({}, "missing required key 'name'"),
        ({"name": 3}, "name: expected a string"),
        ({"name": "x", "mode": "c"}, "mode: 'c' is not one of"),
        ({"name": "x", "inner": {"gain": "big"}}, "inner.gain: expected a number"),
        ({"name": "x", "widths": [1, True]}, r"widths\[1\]: expected an integer"),
        ({"name": "x", "inner": {"gain": -1.0}}, "inner.gain must be >= 0"),
        ({"name": "x", "limit_m": "far"}, "limit_m"),
    ],
)
def test_bad_values(data, pattern):
    with pytest.raises(ConfigError, match=pattern):
        from_dict(Outer, data, source="f.yaml")


def test_bad_yaml_and_missing_file(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("name: [unclosed\n")
    with pytest.raises(ConfigError, match="bad.yaml: not valid YAML"):
        load_config(Outer, p)
    with pytest.raises(ConfigError, match="cannot read config"):
        load_config(Outer, tmp_path / "nope.yaml")
    p.write_text("- a\n- b\n")
    with pytest.raises(ConfigError, match="top level must be a mapping"):
        load_config(Outer, p)


def test_merge_is_recursive():
    assert merge({"a": {"b": 1, "c": 2}}, {"a": {"c": 3}}) == {"a": {"b": 1, "c": 3}}
