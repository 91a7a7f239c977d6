"""A against zero-shot on bootstrap intervals (issue 20's goals), on synthetic curves with
known verdicts."""

import pytest

from training.experiments.transfer import compare_zero_shot


def _p(epoch: int, d: float | None, sd: float, done: int = 3) -> dict:
    return {"epoch": epoch, "aggregate": {"d_bar_m": d, "d_bar_bootstrap_std_m": sd,
                                          "completed_runs": done, "runs": 3}}  # fmt: skip


def test_verdicts_follow_the_intervals():
    # zero-shot 50 m +- 1.96 * 2 = 46.08-53.92 m
    curves = {"A": [_p(0, 50.0, 2.0), _p(5, 40.0, 2.0), _p(10, 44.0, 2.0), _p(20, 60.0, 2.0),
                    _p(30, 57.0, 2.0), _p(40, None, float("nan")), _p(50, 30.0, 1.0)]}  # fmt: skip
    res = compare_zero_shot(curves)
    v = {q["epoch"]: q["verdict"] for q in res["points"]}
    # 40 +- 3.92 ends below 46.08; 44 +- 3.92 reaches 47.92 (overlap); 60 - 3.92 > 53.92;
    # 57 - 3.92 = 53.08 < 53.92 (overlap); no pass at all is worse than any zero-shot d-bar
    assert v == {5: "better", 10: "within", 20: "worse", 30: "within", 40: "worse", 50: "better"}
    assert res["worse_at"] == [20, 40] and res["better_at"] == [5, 50]
    assert res["last_epoch_verdict"] == "better"
    assert res["zero_shot"]["low_m"] == pytest.approx(50 - 1.96 * 2)
    # completion stands beside each verdict (d-bar counts passes only)
    zero_failed = compare_zero_shot({"A": [_p(0, 20.0, 1.0, done=0), _p(5, 30.0, 1.0)]})
    assert zero_failed["zero_shot"]["completed_runs"] == 0
    assert (
        zero_failed["points"][0] | {"verdict": "worse", "completed_runs": 3, "runs": 3}
        == zero_failed["points"][0]
    )


def test_a_wider_interval_turns_a_verdict_into_an_overlap():
    curves = {"A": [_p(0, 50.0, 2.0), _p(5, 40.0, 2.0)]}
    assert compare_zero_shot(curves, z=1.0)["points"][0]["verdict"] == "better"
    assert compare_zero_shot(curves, z=3.0)["points"][0]["verdict"] == "within"


def test_no_epoch_zero_gives_nothing_to_compare():
    assert compare_zero_shot({"A": [_p(5, 40.0, 2.0)]}) == {}
