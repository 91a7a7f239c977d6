"""What the environment's two backends share: the frame they return and the bridge config.

A backend flies one vehicle in lockstep: ``reset(seed)`` starts an episode at frame 0,
``step(pwm)`` holds RC channels 1, 2, 4 at ``pwm`` for one control frame, and both return
the frame's ``Telemetry``: the LOCAL_POSITION_NED and ATTITUDE fields the companion reads,
as the wire carries them (float32, time_boot_ms in whole ms). The environment feeds them
to ``StatePipeline`` itself, so the state comes from one place for both backends.

Both backends load the same bridge config (a ``configs/bridge/*.yaml`` file, or the
bridge's defaults) with ``ENV_BRIDGE_OVERRIDES`` on top.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from common.config import from_dict, merge, read_yaml
from sim_bridge.config import BridgeConfig

#: Set on top of the user's bridge config: a lockstep bridge waits for the learner up to its
#: limit (an RL update between two steps may take long; the default 2 s would let the
#: vehicle fly on alone) and never drops the environment as a silent peer, s.
ENV_BRIDGE_OVERRIDES = {"lockstep_timeout_s": 600.0, "peer_timeout_s": 86400.0}


@dataclass(frozen=True)
class Telemetry:
    """One control frame as the companion receives it."""

    time_boot_ms: int
    """Vehicle (simulation) time of the frame, ms."""
    local_position_ned: tuple[float, float, float, float, float, float]
    """LOCAL_POSITION_NED x, y, z (m, north-east-down from the track origin) and vx, vy, vz (m/s)."""
    attitude: tuple[float, float, float, float, float, float]
    """ATTITUDE roll, pitch, yaw (rad) and rollspeed, pitchspeed, yawspeed (body rates, rad/s)."""
    crashed: str | None
    """None while flying, else why the vehicle crashed (the bridge's STATUSTEXT over MAVLink)."""


class Backend(Protocol):
    """A lockstep vehicle (module docstring)."""

    def reset(self, seed: int) -> Telemetry: ...

    def step(self, pwm_1_2_4: tuple[int, int, int]) -> Telemetry: ...

    def close(self) -> None: ...


def bridge_config_data(path: str | None) -> dict:
    """The bridge config mapping the environment runs: ``path`` (None: the defaults) with
    ``ENV_BRIDGE_OVERRIDES`` merged on top."""
    return merge(read_yaml(path) if path else {}, ENV_BRIDGE_OVERRIDES)


def load_bridge_config(path: str | None) -> BridgeConfig:
    """``bridge_config_data(path)`` as a typed config (unknown keys rejected, file named)."""
    return from_dict(BridgeConfig, bridge_config_data(path), source=path or "<bridge defaults>")
