"""MAVSDK (version 4, the native binding) against a real bridge process: connect,
telemetry, mission download and a parameter read, with no warnings from the bridge."""

import asyncio
import math

import pytest
from bridge_fixture import running_bridge
from mavclient import Client

mavsdk = pytest.importorskip("mavsdk")
pytestmark = pytest.mark.slow


async def _session(port: int) -> dict:
    from mavsdk import ComponentType, Configuration
    from mavsdk.asyncio import Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as sdk:
        await sdk.add_any_connection(f"udpout://127.0.0.1:{port}")
        system = await sdk.first_autopilot(timeout_s=15.0)
        assert system is not None, "MAVSDK found no autopilot"
        tel = TelemetryAsync(system)
        for _ in range(100):  # the latest values; NaN until the first messages land
            att, pos = await tel.attitude_euler(), await tel.position()
            if not math.isnan(att.roll_deg) and not math.isnan(pos.latitude_deg):
                break
            await asyncio.sleep(0.1)
        items = await asyncio.wait_for(MissionRawAsync(system).download_mission(), 30)
        sysid = await asyncio.wait_for(ParamAsync(system).get_param_int("SYSID_THISMAV"), 10)
        return {"id": await system.get_system_id(), "att": att, "pos": pos, "items": items,
                "sysid": sysid}  # fmt: skip


def test_mavsdk_connects_reads_telemetry_mission_and_parameters(tmp_path):
    cfg = tmp_path / "fast_reports.yaml"
    cfg.write_text("status_interval_s: 0.3\n")  # rejects would be announced within 0.3 s
    with running_bridge("--clock", "realtime", "--mission", "configs/tracks/task1.yaml",
                        "--config", str(cfg)) as (_, port):  # fmt: skip
        watcher = Client(port)  # a second ground station: sees what the bridge announces
        got = asyncio.run(_session(port))
        msgs = watcher.collect(1.0)  # everything since it connected is in its socket
        texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
        watcher.close()
    assert got["id"] == 1 and got["sysid"] == 1
    assert abs(got["att"].roll_deg) < 5 and got["pos"].latitude_deg == pytest.approx(59.0, abs=0.1)
    assert got["pos"].absolute_altitude_m == pytest.approx(1524, abs=100)
    assert [it.seq for it in got["items"]] == list(range(7))  # home, 5 waypoints, DO_JUMP
    assert got["items"][1].command == 16 and got["items"][1].z == pytest.approx(1524.0)
    assert not any("rejected" in t for t in texts), texts
