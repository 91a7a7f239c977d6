"""The in-process flight path (issue 18, lever 4): one bridge core and one companion core,
driven by their own processes over UDP or by ``training.experiments.inprocess`` in one
process. The same spec must give the same flight, frame by frame; the check that a study
runs on a sample of its flights must be able to fail."""

import gc
import logging
import os

import numpy as np
import pytest

from training.experiments import executors, inprocess, pathcheck
from training.experiments.executors import ExecutorConfig, PathMismatchError
from training.experiments.rollout import EpisodeSpec, RolloutError, fly_episode

TRACK = "configs/tracks/task1.yaml"


def _spec(tmp_path, name: str, *, seed: int = 5, path: str = "inprocess", **kw) -> EpisodeSpec:
    base = dict(pilot="expert", track=TRACK, seed=seed, waypoints=2, max_sim_s=200.0,
                bridge_config="configs/bridge/eval.yaml")  # fmt: skip
    base.update(kw)
    return EpisodeSpec(name=name, out_dir=str(tmp_path), path=path, **base)


@pytest.fixture(scope="module")
def both_ways(tmp_path_factory):
    """One seed flown over MAVLink and in process, the expert flying with an expert
    shadow (DAgger's labels in the tlog): the two records."""
    tmp = tmp_path_factory.mktemp("paths")
    kw = dict(shadow="expert")
    udp = fly_episode(_spec(tmp, "udp", path="mavlink", **kw))
    mem = fly_episode(_spec(tmp, "mem", path="inprocess", **kw))
    return udp, mem


def test_one_seed_is_the_same_flight_both_ways(both_ways):
    udp, mem = both_ways
    assert udp["exit_code"] == mem["exit_code"] == 0, (udp["exit_reason"], mem["exit_reason"])
    assert (udp["path"], mem["path"]) == ("mavlink", "inprocess")
    result = pathcheck.compare_flights(mem["tlog"], udp["tlog"])
    assert result["identical"], result["differences"]
    n = result["frames"][0]
    assert n > 500  # two waypoints of task 1: a real flight, not a stub
    frames = pathcheck.flight_frames(mem["tlog"])
    # every frame answered, with a label from the shadow: the comparison saw them
    assert not np.isnan(frames["RC_CHANNELS_OVERRIDE.chan1_raw"][:-1]).any()
    assert (~np.isnan(frames["DEBUG_VECT.x"])).sum() >= n - 2
    su, sm = udp["summary"], mem["summary"]
    assert su["passes"] == sm["passes"]
    assert su["frames"] == sm["frames"]
    assert su["shadow"] == sm["shadow"]


def test_the_comparison_fails_on_another_flight(both_ways, tmp_path):
    """The same pilot and track from another seed's start: the check must say so."""
    _, mem = both_ways
    other = fly_episode(_spec(tmp_path, "other", seed=6, shadow="expert"))
    result = pathcheck.compare_flights(mem["tlog"], other["tlog"])
    assert not result["identical"]
    assert any("ATTITUDE" in d or "frames" in d for d in result["differences"])


def test_a_checked_flight_carries_its_mavlink_check(tmp_path):
    rec = fly_episode(_spec(tmp_path, "chk", path="checked"))
    assert rec["path"] == "inprocess" and rec["exit_code"] == 0
    check = rec["mavlink_check"]
    assert check["comparable"] and check["identical"], check
    assert check["frames"][0] == check["frames"][1] > 500
    assert os.path.isfile(check["tlog"]) and check["tlog"].endswith("chk-mavlink.tlog")


def test_an_in_process_flight_leaves_the_process_as_it_found_it(tmp_path):
    root = logging.getLogger()
    handlers, level, cwd = root.handlers[:], root.level, os.getcwd()
    rec = fly_episode(_spec(tmp_path, "clean", waypoints=1))
    assert rec["exit_code"] == 0
    assert root.handlers == handlers and root.level == level and os.getcwd() == cwd
    assert gc.get_freeze_count() == 0  # Companion.run froze the flight: thawed again
    assert "completed" in open(rec["companion_log"]).read()  # its final line went there
    assert "stopping at t=" in open(rec["bridge_log"]).read()


def test_a_bridge_that_cannot_start_is_a_rollout_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("no_such_setting: 1\n")
    with pytest.raises(RolloutError, match="no_such_setting"):
        inprocess.fly_inprocess(_spec(tmp_path, "bad", bridge_config=str(bad)))


def test_plan_paths_checks_the_first_flights_of_a_batch():
    specs = [EpisodeSpec(name=f"s{i}", out_dir="x", pilot="expert", track=TRACK) for i in range(4)]
    cfg = ExecutorConfig(mavlink_check=2)
    assert [s.path for s in executors.plan_paths(specs, cfg)] == [
        "checked", "checked", "inprocess", "inprocess"]  # fmt: skip
    mav = ExecutorConfig(flights="mavlink")
    assert {s.path for s in executors.plan_paths(specs, mav)} == {"mavlink"}
    with pytest.raises(ValueError, match="path must be one of"):
        EpisodeSpec(name="x", out_dir="x", pilot="expert", track=TRACK, path="carrier-pigeon")


def test_check_paths_fails_loudly_on_a_difference():
    ok = {"name": "a", "mavlink_check": {"comparable": True, "identical": True}}
    busy = {"name": "b", "mavlink_check": {"comparable": False, "why": "link lost"}}
    plain = {"name": "c"}
    assert executors.check_paths([ok, busy, plain], "t") == {
        "checked": 2, "identical": 1, "not_comparable": 1}  # fmt: skip
    bad = {"name": "d", "mavlink_check": {"comparable": True, "identical": False,
                                          "differences": ["ATTITUDE.roll differs"]}}  # fmt: skip
    with pytest.raises(PathMismatchError, match="d: ATTITUDE.roll differs"):
        executors.check_paths([ok, bad], "t")


def test_a_vehicle_that_never_advances_ends_at_the_wall_clock_limit(tmp_path):
    """A lockstep bridge that refuses every override (another GCS system id) holds frame 0
    for ever; in process, as over MAVLink, the flight stops at its wall-clock limit."""
    cfg = tmp_path / "other_gcs.yaml"
    cfg.write_text("gcs_sysid: 42\n")
    rec = fly_episode(_spec(tmp_path, "held", bridge_config=str(cfg), wall_timeout_s=3.0))
    assert rec["exit_code"] == -1 and rec["exit_reason"] == "wall-clock timeout"
    assert "wall time" in open(rec["companion_log"]).read()


def test_a_signed_link_flies_in_process(tmp_path):
    """MAVLink 2 signing on both ends: the bridge accepts the companion's signed overrides
    (nothing rejected) and the flight is the unsigned flight, frame for frame."""
    key = tmp_path / "signing.key"
    key.write_text("ab" * 32)
    bcfg, ccfg = tmp_path / "bridge.yaml", tmp_path / "companion.yaml"
    bcfg.write_text(f"signing_key_file: {key}\ninitial_jitter:\n  position_m: 100.0\n")
    ccfg.write_text(f"link:\n  signing_key_file: {key}\n")
    plain = tmp_path / "plain.yaml"
    plain.write_text("initial_jitter:\n  position_m: 100.0\n")
    signed = fly_episode(_spec(tmp_path, "signed", bridge_config=str(bcfg),
                               companion_config=str(ccfg), waypoints=1))  # fmt: skip
    unsigned = fly_episode(_spec(tmp_path, "unsigned", bridge_config=str(plain), waypoints=1))
    assert signed["exit_code"] == unsigned["exit_code"] == 0, signed["exit_reason"]
    assert "rejected: none" in open(signed["bridge_log"]).read()
    result = pathcheck.compare_flights(signed["tlog"], unsigned["tlog"])
    assert result["identical"], result["differences"]
