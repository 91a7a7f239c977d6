"""``python -m training dagger`` on tiny counts: real flights of the policy with the expert
as shadow, relabelled and aggregated; each round's dataset grows by the shadow-labelled
flights and its labels are the shadow's, not the sticks the policy flew."""

import hashlib
import json
import math
import subprocess
import sys
from pathlib import Path

import dagger_fakes
import numpy as np
import pytest

from common.jsonio import read_json
from training.experiments.dagger import DaggerSettings, flight_rank
from training.experiments.rollout import EpisodeSpec, fly_episode

pytestmark = pytest.mark.slow


def _dagger(tmp_path, seed: int, *args: str) -> tuple[subprocess.CompletedProcess, Path]:
    """One expert lap of task 1, then ``training dagger`` on it with ``args``."""
    demo = fly_episode(EpisodeSpec(name="demo", out_dir=str(tmp_path / "demos"), pilot="expert",
                                   track="configs/tracks/task1.yaml", laps=1, max_sim_s=600, seed=seed))  # fmt: skip
    assert demo["exit_code"] == 0
    out = tmp_path / "dagger"
    res = subprocess.run(
        [sys.executable, "-m", "training", "dagger", demo["tlog"], "--out-dir", str(out),
         "--laps", "1", "--workers", "1", *args],
        capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    return res, out


def test_dagger_round_trip(tmp_path):
    res, out = _dagger(tmp_path, 3, "--rounds", "1", "--flights", "1", "--epochs", "3")
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-3000:]
    rec = read_json(out / "dagger.json")
    assert [r["round"] for r in rec["rounds"]] == [0, 1]
    assert len(rec["rounds"][1]["tlogs"]) == 2 and rec["rounds"][1]["flights"][0]["tlog"]
    assert (out / "policy.pt").is_file() and (out / "policy.policy.npz").is_file()
    with (
        np.load(out / "round0" / "dataset.npz") as z0,
        np.load(out / "round1" / "dataset.npz") as z1,
    ):
        meta1 = json.loads(str(z1["meta"]))
        assert len(z1["u"]) > len(z0["u"])
        flown = z1["log_id"] == 1  # the policy's flight: labelled by the shadow
        assert flown.any()
    summary = json.loads((out / "round1" / "dagger_00.summary.json").read_text())
    # one label per flown frame (a frame before the first position has no state, no label)
    assert summary["shadow"]["pilot"] == "expert"
    assert summary["frames"] - 2 <= summary["shadow"]["labels"] <= summary["frames"]
    assert meta1["config"]["labels"] == "auto"
    demo_counts, flown_counts = (s["counts"] for s in meta1["sources"])
    assert demo_counts["shadow_labels"] == 0 and demo_counts["samples_shadow_labelled"] == 0
    assert flown_counts["samples_shadow_labelled"] == flown_counts["samples"] > 0
    # the same command again keeps every round: no flight, no training
    tlog = Path(rec["rounds"][1]["flights"][0]["tlog"])
    stamps = {p: p.stat().st_mtime_ns for p in (tlog, out / "round1" / "policy.pt")}
    again = subprocess.run(res.args, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-3000:]
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert again.stderr.count("kept") >= 3  # round 0 and 1 trainings, round 1's flights
    assert read_json(out / "dagger.json")["rounds"] == rec["rounds"]


def _sha(path) -> str:
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def test_selection_keeps_the_candidate_that_flew_best(tmp_path):
    """Closed-loop selection on BC (no rounds): two networks on the same data, each flown
    on the same seed; the kept policy is byte for byte the best-ranked candidate's."""
    res, out = _dagger(tmp_path, 4, "--rounds", "0", "--epochs", "2", "--select-candidates",
                       "2", "--select-flights", "1", "--flight-seed", "500")  # fmt: skip
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-3000:]
    sel = read_json(out / "dagger.json")["selection"]
    cands = sel["candidates"]
    assert [c["seed"] for c in cands] == [0, 1000]
    assert [c["flights"][0]["seed"] for c in cands] == [600, 600]  # the same flight for each
    best = min(range(2), key=lambda i: flight_rank(cands[i]["flights"]))
    assert sel["selected"] == best
    kept = cands[best]["policy"].removesuffix(".pt") + ".policy.npz"
    assert _sha(out / "policy.policy.npz") == _sha(kept)
    assert "<- kept" in res.stdout


def test_flight_rank_orders_completion_then_waypoints_then_d_bar():
    def f(done, wps, d):
        return {"completed": done, "waypoints_passed": wps, "d_bar_m": d}

    ranked = sorted(
        [[f(True, 5, 90.0), f(False, 2, math.nan)], [f(True, 5, 40.0), f(True, 5, 60.0)],
         [f(True, 5, 10.0), f(False, 4, 20.0)], [f(False, 3, 5.0), f(False, 3, 5.0)]],
        key=flight_rank,
    )  # fmt: skip
    assert [r[0]["d_bar_m"] for r in ranked] == [40.0, 10.0, 90.0, 5.0]


def test_selection_settings_are_checked():
    with pytest.raises(ValueError, match="select_candidates"):
        DaggerSettings(select_candidates=0)
    with pytest.raises(ValueError, match="seed layout"):
        DaggerSettings(rounds=9, select_candidates=2)


def test_selection_resumes_without_retraining_a_candidate(tmp_path, monkeypatch):
    """A candidate trained with the same command is kept (an interrupted selection
    resumes at its flights); a different command trains again."""
    from training.experiments import dagger, evaluate

    trained = []

    def fake_train(cmd, _log):
        out = Path(cmd[cmd.index("--out") + 1])
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(b"pt")
        out.with_suffix(".policy.npz").write_bytes(b"npz")
        trained.append(out)

    def fake_flights(specs, **_kw):
        good = "cand1" in specs[0].out_dir
        return [{"name": s.name, "seed": s.seed, "completed": good, "waypoints_passed": 5,
                 "d_bar_m": 50.0, "failure": None, "tlog": ""} for s in specs]  # fmt: skip

    monkeypatch.setattr(dagger, "_run", fake_train)
    monkeypatch.setattr(evaluate, "run_many", fake_flights)
    first = tmp_path / "round2" / "policy.pt"
    fake_train(["--out", str(first)], None)  # the last round's network
    trained.clear()
    kw = dict(aircraft="f16", task="task1", train_config="configs/train/bcpilot.yaml", seed=7,
              flight_seed=300, epochs=None, bridge_config=None, workers=1, progress=False,
              log_file=None)  # fmt: skip
    s = DaggerSettings(select_candidates=3, select_flights=1)
    best, rec = dagger.select_by_flights(tmp_path / "d.npz", first, tmp_path / "sel", s, **kw)
    assert len(trained) == 2 and rec["selected"] == 1 and best == trained[0]
    best2, rec2 = dagger.select_by_flights(tmp_path / "d.npz", first, tmp_path / "sel", s, **kw)
    assert len(trained) == 2 and rec2 == rec and best2 == best
    dagger.select_by_flights(tmp_path / "d.npz", first, tmp_path / "sel", s, **{**kw, "seed": 8})
    assert len(trained) == 4


def test_an_interrupted_loop_resumes_at_the_round_it_stopped_in(tmp_path, monkeypatch):
    """Round 1's training fails; the re-run keeps round 0's training and round 1's flights
    and runs only what had not finished (``_run`` and ``run_many`` replaced)."""
    from common.errors import BcpilotError
    from training.experiments import dagger, evaluate

    ran, flown, fail = [], [], {"round1": True}

    def fake_run(cmd, _log):
        out = Path(cmd[cmd.index("--out") + 1])
        if cmd[3] == "train" and out.parent.name in fail and fail.pop(out.parent.name):
            raise BcpilotError("killed")
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(b"x")
        if cmd[3] == "train":
            out.with_suffix(".policy.npz").write_bytes(b"npz")
        ran.append((out.parent.name, cmd[3]))

    fake_flights = dagger_fakes.fake_flights(lambda s: flown.append(s.name))

    monkeypatch.setattr(dagger, "_run", fake_run)
    monkeypatch.setattr(evaluate, "run_many", fake_flights)
    demo = tmp_path / "demo.tlog"
    demo.write_bytes(b"demo")
    s = DaggerSettings(rounds=1, flights_per_round=2, laps_per_flight=1)
    kw = dict(train_config="configs/train/bcpilot.yaml", seed=7, bridge_config=None)
    with pytest.raises(BcpilotError, match="killed"):
        dagger.run_dagger([str(demo)], tmp_path / "d", s, **kw)
    assert ran == [("round0", "dataset"), ("round0", "train"), ("round1", "dataset")]
    assert flown == ["dagger_00", "dagger_01"]
    rec = dagger.run_dagger([str(demo)], tmp_path / "d", s, **kw)
    assert ran[3:] == [("round1", "dataset"), ("round1", "train")]  # round 0 kept
    assert flown == ["dagger_00", "dagger_01"]  # round 1's flights kept
    assert len(rec["rounds"][1]["tlogs"]) == 3
    ran.clear()
    dagger.run_dagger([str(demo)], tmp_path / "d", s, **{**kw, "seed": 8})  # new work
    assert ("round0", "train") in ran


def test_dagger_from_a_base_policy_fine_tunes_it_every_round(tmp_path, monkeypatch):
    """``--base``: round 0 is the base itself (nothing trained), each round's policy is
    ``training finetune BASE`` with the levers given, and a changed base is new work
    (``_run`` and ``run_many`` replaced: the commands and what is kept are under test)."""
    from training.experiments import dagger, evaluate

    ran, flown = [], []

    def fake_run(cmd, _log):
        out = Path(cmd[cmd.index("--out") + 1])
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(b"x")
        if cmd[3] in ("train", "finetune"):
            out.with_suffix(".policy.npz").write_bytes(b"npz")
        ran.append(cmd[3:])

    fake_flights = dagger_fakes.fake_flights(
        lambda s: flown.append((s.pilot, s.aircraft, s.shadow))
    )

    monkeypatch.setattr(dagger, "_run", fake_run)
    monkeypatch.setattr(evaluate, "run_many", fake_flights)
    demo = tmp_path / "demo.tlog"
    demo.write_bytes(b"demo")
    base = tmp_path / "base" / "model.pt"
    base.parent.mkdir()
    base.write_bytes(b"base")
    base.with_name("model.policy.npz").write_bytes(b"base npz")
    s = DaggerSettings(rounds=2, flights_per_round=1, laps_per_flight=1)
    kw = dict(aircraft="f15", train_config="configs/train/bcpilot.yaml", bridge_config=None,
              base_policy=base, finetune_args=["--replay", "base", "--replay-fraction", "0.3"])  # fmt: skip
    rec = dagger.run_dagger([str(demo)], tmp_path / "d", s, **kw)
    assert rec["rounds"][0]["policy"] == str(base) and rec["base_policy"] == str(base)
    assert [c[0] for c in ran] == ["dataset", "finetune", "dataset", "finetune"]  # no round 0
    for c in ran[1::2]:
        assert c[1] == str(base) and c[-4:] == ["--replay", "base", "--replay-fraction", "0.3"]
    assert flown[0] == (evaluate.pilot_arg(str(base)), "f15", "expert")  # the base flies first
    assert flown[1][0] == evaluate.pilot_arg(str(tmp_path / "d" / "round1" / "policy.pt"))
    ran.clear()
    dagger.run_dagger([str(demo)], tmp_path / "d", s, **kw)
    assert ran == []  # everything kept
    base.write_bytes(b"another base")
    dagger.run_dagger([str(demo)], tmp_path / "d", s, **kw)
    assert [c[0] for c in ran] == ["dataset", "finetune"] * 2  # a new base: trained again
    with pytest.raises(Exception, match="no such checkpoint"):
        dagger.run_dagger(
            [str(demo)], tmp_path / "e", s, **{**kw, "base_policy": tmp_path / "x.pt"}
        )
