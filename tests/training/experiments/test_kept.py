"""Work kept between runs (``training.experiments.kept``): keys, marks and the flight store
that let an interrupted study, demo, DAgger loop or transfer study resume. The pool is
replaced here (unit tests of one function); the end-to-end resumes are in test_dagger.py
and test_demo_quick.py."""

import subprocess
import sys

import pytest

from common.jsonio import read_json
from training.experiments import evaluate, kept
from training.experiments.rollout import EpisodeSpec


def _spec(name: str, seed: int, pilot: str = "expert") -> EpisodeSpec:
    return EpisodeSpec(name=name, out_dir="x", pilot=pilot, track="configs/tracks/task1.yaml",
                       laps=1, max_sim_s=60, seed=seed)  # fmt: skip


class Pool:
    """evaluate.run_many's stand-in: records what it was asked to fly; can stop after
    ``stop_after`` flights as a killed pool would (the results so far were reported)."""

    def __init__(self, monkeypatch, stop_after: int | None = None, lose=()) -> None:
        self.flown: list[str] = []
        self.stop_after = stop_after
        self.lose = list(lose)  # names whose next flight loses the link to its bridge
        monkeypatch.setattr(evaluate, "run_many", self)

    def __call__(self, specs, *, on_result=None, **_kw):
        out = []
        for n, s in enumerate(specs):
            if self.stop_after is not None and len(self.flown) >= self.stop_after:
                raise KeyboardInterrupt
            self.flown.append(s.name)
            rec = {"name": s.name, "seed": s.seed, "completed": True, "exit_code": 0}
            if s.name in self.lose:
                self.lose.remove(s.name)
                rec.update(completed=False, exit_code=kept.LINK_LOST, exit_reason="link lost")
            if on_result is not None:
                on_result(n, rec)
            out.append(rec)
        return out


def test_key_follows_yaml_content_not_its_path(tmp_path):
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text("x: 1\n")
    b.write_text("x: 1\n")
    assert kept.key(["cmd", str(a)]) == kept.key(["cmd", str(b)])
    b.write_text("x: 2\n")
    assert kept.key(["cmd", str(a)]) != kept.key(["cmd", str(b)])
    assert kept.key({"k": [1, 2]}) == kept.key({"k": (1, 2)})
    assert kept.file_sha(tmp_path / "missing") == ""


def test_a_mark_keeps_only_the_same_work_with_its_outputs(tmp_path):
    mark, out = tmp_path / "m.json", tmp_path / "out.bin"
    assert not kept.is_kept(mark, "k1", [out])
    out.write_bytes(b"x")
    kept.keep(mark, "k1", commands=[["a"]])
    assert kept.is_kept(mark, "k1", [out])
    assert not kept.is_kept(mark, "k2", [out])  # other inputs
    assert not kept.is_kept(mark, "k1", [out], fresh=True)
    out.unlink()
    assert not kept.is_kept(mark, "k1", [out])  # the output is gone
    out.write_bytes(b"x")
    mark.write_text("{not json")
    assert not kept.is_kept(mark, "k1", [out])  # a damaged mark is no record


def test_step_kept_runs_once_and_again_when_its_inputs_change(tmp_path):
    out, runs = tmp_path / "o", []

    def do():
        runs.append(1)
        out.write_text("made")

    assert not kept.step_kept(tmp_path / "m.json", "k", [out], do)
    assert kept.step_kept(tmp_path / "m.json", "k", [out], do)
    assert len(runs) == 1
    assert not kept.step_kept(tmp_path / "m.json", "k2", [out], do)
    assert len(runs) == 2


def test_a_failed_step_leaves_no_mark(tmp_path):
    def do():
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        kept.step_kept(tmp_path / "m.json", "k", [], do)
    assert not (tmp_path / "m.json").exists()


def test_json_kept_makes_once(tmp_path):
    made = []

    def make():
        made.append(1)
        return {"value": len(made)}

    p = tmp_path / "r.json"
    assert kept.json_kept(p, "k", make)["value"] == 1
    assert kept.json_kept(p, "k", make) == {"value": 1, "key": "k"}
    assert kept.json_kept(p, "k2", make)["value"] == 2


def test_flights_are_kept_by_spec_and_policy_and_others_stay(tmp_path, monkeypatch):
    pool, store = Pool(monkeypatch), tmp_path / "flights.json"
    pol = tmp_path / "p.policy.npz"
    pol.write_bytes(b"one")
    specs = [_spec(f"f{i}", i, f"bc:{pol}") for i in range(3)]
    items = [({"set": i}, s, None) for i, s in enumerate(specs)]

    first = kept.fly_kept(items, store)
    assert pool.flown == ["f0", "f1", "f2"]
    assert [f["set"] for f in first] == [0, 1, 2] and all("key" in f for f in first)
    assert kept.fly_kept(items, store) == first and len(pool.flown) == 3
    # asking for one flight only: the other two stay in the store and are kept later
    kept.fly_kept(items[:1], store)
    assert len(read_json(store)["other_flights"]) == 2 and len(pool.flown) == 3
    kept.fly_kept(items, store)
    assert len(pool.flown) == 3
    # a new policy file is a new flight
    pol.write_bytes(b"two")
    kept.fly_kept(items, store)
    assert pool.flown[3:] == ["f0", "f1", "f2"]


def test_an_interrupted_pool_resumes_at_the_flights_it_had_not_finished(tmp_path, monkeypatch):
    specs = [_spec(f"f{i}", i) for i in range(12)]
    items = [({}, s, None) for s in specs]
    store = tmp_path / "flights.json"
    pool = Pool(monkeypatch, stop_after=7)
    with pytest.raises(KeyboardInterrupt):
        kept.fly_kept(items, store, unflyable={11: {"name": "f11", "completed": False}})
    saved = read_json(store)["other_flights"]
    assert len(saved) == 5  # saved every fifth flight
    pool.stop_after = None
    flights = kept.fly_kept(items, store, unflyable={11: {"name": "f11", "completed": False}})
    assert pool.flown[7:] == [f"f{i}" for i in range(5, 11)]  # the five saved are not flown again
    assert [f["name"] for f in flights] == [s.name for s in specs]
    assert flights[11]["completed"] is False
    assert read_json(store)["flights"] == flights


def test_a_flight_that_lost_its_bridge_is_flown_again_and_never_kept(tmp_path, monkeypatch):
    """Link lost against our own bridge says the machine was too busy, not how the pilot
    flew: such a flight is flown once more at once, and a stored one is flown again."""
    items = [({}, _spec(f"f{i}", i), None) for i in range(3)]
    store = tmp_path / "flights.json"
    pool = Pool(monkeypatch, lose=["f1"])
    flights = kept.fly_kept(items, store)
    assert pool.flown == ["f0", "f1", "f2", "f1"]
    assert [f["completed"] for f in flights] == [True, True, True]
    # lost twice: the record says so, and the store does not keep it for the next run
    pool = Pool(monkeypatch, lose=["f2", "f2"])
    flights = kept.fly_kept(items, store, fresh=True)
    assert pool.flown == ["f0", "f1", "f2", "f2"] and flights[2]["exit_code"] == kept.LINK_LOST
    assert kept.fly_kept(items, store)[2]["completed"] and pool.flown[4:] == ["f2"]


def test_help_of_the_resuming_commands_names_fresh():
    for cmd in ("demo", "study"):
        res = subprocess.run([sys.executable, "-m", "training", cmd, "--help"],
                             capture_output=True, text=True, timeout=60)  # fmt: skip
        assert res.returncode == 0 and "--fresh" in res.stdout


def test_stored_flights_are_found_by_key_wherever_the_last_stage_left_them(tmp_path, monkeypatch):
    """A run folder shared by two configs: the second one's eval stage leaves the first's
    flights under ``other_flights``; reading the first config's flights back (a
    ``--stages summary`` run) must give exactly its records, in its order."""
    from common.errors import BcpilotError

    pool, store = Pool(monkeypatch), tmp_path / "flights.json"
    mine = [({"set": i}, _spec(f"a{i}", i), None) for i in range(3)]
    theirs = [({"set": 9}, _spec(f"b{i}", 10 + i), None) for i in range(2)]
    first = kept.fly_kept(mine, store)
    kept.fly_kept(theirs, store)
    assert [f["name"] for f in read_json(store)["flights"]] == ["b0", "b1"]
    assert kept.stored_flights(mine, store) == first
    assert len(pool.flown) == 5  # reading flies nothing
    # an item that cannot fly gets the record given for it
    gone = {1: {"name": "a1", "completed": False, "exit_reason": "no policy"}}
    got = kept.stored_flights(mine, store, unflyable=gone)
    assert got[1]["exit_reason"] == "no policy" and got[0] == first[0]
    # an item never flown is a clear error naming it
    with pytest.raises(BcpilotError, match="1 of 4 .*a3"):
        kept.stored_flights([*mine, ({"set": 3}, _spec("a3", 3), None)], store)
