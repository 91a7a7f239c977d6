"""DAgger flights off the demonstration task (issue 19, task 3's path): a recipe's
``dagger: {track: ..., waypoints_per_flight: ...}`` flies each round's flights on a training
track, a new draw of a ``random_turns`` track file per flight; without it the specs are
exactly those of before (the demonstration task, laps)."""

from dataclasses import replace

import pytest

from common.config import read_yaml
from common.errors import ConfigError
from common.trackfile import load_track
from training.experiments import evaluate
from training.experiments.dagger import DaggerSettings
from training.experiments.dagger_flights import flight_tracks, round_specs

TRAIN = "configs/tracks/train_random_turns.yaml"


def test_the_default_flies_the_demonstration_task_as_before(tmp_path):
    s = DaggerSettings(rounds=2, flights_per_round=3, laps_per_flight=2, shadow="expert")
    got = round_specs(s, "bc:p.npz", "task1", tmp_path, aircraft="f16", seed0=12100,
                      bridge_config="configs/bridge/eval.yaml")  # fmt: skip
    before = evaluate.evaluation_specs(
        pilot="bc:p.npz", task="task1", out_dir=tmp_path, aircraft="f16", runs=3, seed0=12100,
        laps=2, prefix="dagger_", bridge_config="configs/bridge/eval.yaml",
    )  # fmt: skip
    assert got == [replace(b, shadow="expert") for b in before]
    assert not list(tmp_path.iterdir())  # no track file written for a task


def test_a_random_turns_track_is_a_new_draw_for_every_flight(tmp_path):
    s = DaggerSettings(flights_per_round=2, track=TRAIN, waypoints_per_flight=6)
    specs = round_specs(s, "bc:p.npz", "task1", tmp_path / "round1", aircraft="f16",
                        seed0=12100, bridge_config=None)  # fmt: skip
    assert [sp.name for sp in specs] == ["dagger_00", "dagger_01"]
    assert [sp.seed for sp in specs] == [12100, 12101]
    assert all(sp.laps is None and sp.waypoints == 6 and sp.shadow == "expert" for sp in specs)
    tracks = [load_track(sp.track)[0] for sp in specs]
    assert [read_yaml(sp.track)["random_turns"]["seed"] for sp in specs] == [12100, 12101]
    assert not (tracks[0].waypoints_enu == tracks[1].waypoints_enu).all()
    assert all(sp.max_sim_s > 0 for sp in specs)
    # the same round again: the same files, the same specs (kept flights stay kept)
    again = round_specs(s, "bc:p.npz", "task1", tmp_path / "round1", aircraft="f16",
                        seed0=12100, bridge_config=None)  # fmt: skip
    assert again == specs
    # a changed template is another file: its flights are new, never the kept ones
    other = tmp_path / "other.yaml"
    other.write_text(open(TRAIN).read().replace("turn_deg_max: 80.0", "turn_deg_max: 60.0"))
    (changed,) = flight_tracks(str(other), tmp_path / "round1", [12100])
    assert changed != specs[0].track


def test_track_flights_send_only_the_last_flights_off_the_task(tmp_path):
    """``track_flights``: the first flights are exactly the base's (the task, laps, the same
    seeds), the last ones fly the training track (a new draw each, waypoints)."""
    base = DaggerSettings(flights_per_round=2, laps_per_flight=2)
    mixed = DaggerSettings(flights_per_round=3, laps_per_flight=2, track=TRAIN,
                           waypoints_per_flight=10, track_flights=1)  # fmt: skip
    args = dict(aircraft="f16", seed0=12100, bridge_config="configs/bridge/eval.yaml")
    want = round_specs(base, "bc:p.npz", "task1", tmp_path, **args)
    got = round_specs(mixed, "bc:p.npz", "task1", tmp_path, **args)
    assert got[:2] == want
    assert got[2].name == "dagger_02" and got[2].seed == 12102
    assert got[2].laps is None and got[2].waypoints == 10 and got[2].shadow == "expert"
    assert read_yaml(got[2].track)["random_turns"]["seed"] == 12102
    every = round_specs(replace(mixed, track_flights=3), "bc:p.npz", "task1", tmp_path, **args)
    assert every == round_specs(replace(mixed, track_flights=None), "bc:p.npz", "task1",
                                tmp_path, **args)  # fmt: skip
    with pytest.raises(ValueError, match="track_flights needs dagger.track"):
        DaggerSettings(track_flights=1)
    with pytest.raises(ValueError, match="track_flights must be 1..flights_per_round"):
        DaggerSettings(flights_per_round=2, track=TRAIN, track_flights=3)


def test_a_fixed_track_or_a_bad_template_is_refused_or_kept_as_it_is(tmp_path):
    assert flight_tracks("task3", tmp_path, [1, 2]) == ["configs/tracks/task3.yaml"] * 2
    bad = tmp_path / "bad.yaml"
    bad.write_text(open(TRAIN).read().replace("leg_m_max: 20000.0", "leg_m_max: 5000.0"))
    with pytest.raises(ConfigError, match="leg_m"):
        flight_tracks(str(bad), tmp_path / "r", [1])
    with pytest.raises(ValueError, match="waypoints_per_flight"):
        DaggerSettings(waypoints_per_flight=0)


def test_a_recipe_s_dagger_track_reaches_the_dagger_command(tmp_path):
    from dagger_fakes import set0_train_commands

    from training.experiments.study_config import load_study_config

    row = {"name": "rt", "train_config": "configs/train/bcpilot.yaml",
           "dagger": {"rounds": 1, "flights_per_round": 1, "laps_per_flight": 1,
                      "track": TRAIN, "waypoints_per_flight": 10}}  # fmt: skip
    cfg = load_study_config("configs/study/quick.yaml", {"recipes": [row]})
    (cmd,) = set0_train_commands(tmp_path, cfg)
    assert cmd[cmd.index("--track") + 1] == TRAIN and cmd[cmd.index("--waypoints") + 1] == "10"
    assert cmd[cmd.index("--task") + 1] == "task1"  # the selection's flights keep the task
    plain = load_study_config("configs/study/quick.yaml",
                              {"recipes": [{**row, "dagger": {"rounds": 1}}]})  # fmt: skip
    (cmd,) = set0_train_commands(tmp_path, plain)
    assert "--track" not in cmd and "--waypoints" not in cmd and "--track-flights" not in cmd
    mixed = load_study_config("configs/study/quick.yaml", {"recipes": [
        {**row, "dagger": {**row["dagger"], "flights_per_round": 3, "track_flights": 1}}]})  # fmt: skip
    (cmd,) = set0_train_commands(tmp_path, mixed)
    assert cmd[cmd.index("--track-flights") + 1] == "1"
    assert cmd[cmd.index("--flights") + 1] == "3"
