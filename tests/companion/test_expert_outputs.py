"""What the expert answers (issue 19, lever 1): ``act`` (its whole path), ``no-tremor``
(delay and hand lag, the tremor left out) and ``decision`` (the noise-free decision)."""

import math

import numpy as np
import pytest

from common.errors import ConfigError
from companion.pilots.expert import CONFIG_DIR, ExpertPilot, load_expert_config
from companion.policies import make_policy
from flightmath.pipeline import StatePipeline
from flightmath.tracks import polygon_track

TRACK = polygon_track("t1", n_sides=5, leg_m=15000, turn_deg=72, alt_m=1524.0)


def _frames(n=200, seed=1):
    """A wandering aircraft (its attitude and rates vary), so every answer differs."""
    rng = np.random.default_rng(seed)
    pipe = StatePipeline(TRACK)
    out = []
    for i in range(n):
        t = 0.1 * i
        pipe.on_position(t, np.array([10.0, 250.0 * t, 1524.0]), np.array([0.0, 250.0, 0.0]))
        roll = 0.5 * math.sin(0.3 * t) + 0.05 * rng.standard_normal()
        out.append(pipe.on_attitude(t, roll, 0.02, 0.0, 0.15 * math.cos(0.3 * t), 0.0, 0.0))
    return out


def _answers(output, frames, seed=4):
    p = ExpertPilot(load_expert_config("f16"), output=output)
    p.reset(TRACK, rng=np.random.default_rng(seed))
    return np.array([p.act(f) for f in frames])


def test_no_tremor_is_the_whole_path_minus_the_tremor():
    frames = _frames()
    act, calm = _answers("act", frames), _answers("no-tremor", frames)
    tremor = act - calm
    sigma = load_expert_config("f16").human.tremor
    inside = np.all(np.abs(act) < 1.0, axis=1)  # where act was not clipped
    np.testing.assert_allclose(tremor[inside].std(axis=0), sigma, rtol=0.3, atol=1e-3)
    # smoother than act, but still delayed and lagged: not the decision itself
    dec = _answers("decision", frames)
    rough = [np.abs(np.diff(a[:, 0])).mean() for a in (act, calm, dec)]
    assert rough[1] < 0.5 * rough[0]
    assert np.abs(calm - dec).max() > 0.01


def test_decision_is_the_noise_free_stick_for_the_frame_itself():
    frames = _frames(50)
    p = ExpertPilot(load_expert_config("f16"), output="decision")
    p.reset(TRACK, rng=np.random.default_rng(0))
    ref = ExpertPilot(load_expert_config("f16"))
    ref.reset(TRACK, rng=np.random.default_rng(0))
    for f in frames:
        np.testing.assert_allclose(p.act(f), ref.decide(f), atol=1e-12)


def test_the_factory_names_the_output():
    assert make_policy("expert").name == "expert"
    assert make_policy("expert:no-tremor").name == "expert:no-tremor"
    assert make_policy("expert:decision").output == "decision"
    with pytest.raises(ConfigError, match="no-tremor"):
        make_policy("expert:calm")
    with pytest.raises(ValueError):
        ExpertPilot(load_expert_config("f16"), output="calm")


def test_another_practice_on_the_same_aircraft(tmp_path):
    """``expert@PRACTICE``: the expert flies that practice file, not the aircraft's own. With
    the tremor at zero it answers ``act`` without the tremor: the same draws, so the answers
    of ``no-tremor`` on the aircraft's own practice (another pilot on the same aircraft)."""
    import yaml

    base = yaml.safe_load((CONFIG_DIR / "expert_f16.yaml").read_text())
    base["human"]["tremor"] = [0.0, 0.0, 0.0]
    calm = tmp_path / "calm.yaml"
    calm.write_text(yaml.safe_dump(base))
    frames = _frames(120)
    p = make_policy(f"expert@{calm}", aircraft="f15")  # the practice wins over the aircraft
    assert p.config.human.tremor == (0.0, 0.0, 0.0) and p.config.aircraft == "f16"
    p.reset(TRACK, rng=np.random.default_rng(4))
    np.testing.assert_array_equal(
        np.array([p.act(f) for f in frames]), _answers("no-tremor", frames)
    )
    assert make_policy("expert:decision@f15").config.aircraft == "f15"
    assert make_policy("expert:decision@f15").output == "decision"
    with pytest.raises(ConfigError, match="after '@'"):
        make_policy("expert@")
    with pytest.raises(ConfigError, match="no expert practice"):
        make_policy("expert@nosuchplane")
    with pytest.raises(ConfigError):
        make_policy(f"expert@{tmp_path / 'missing.yaml'}")
