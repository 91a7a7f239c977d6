"""Evaluation flights during training (``training.experiments.overlap``): the flight store
is replaced here (a unit test of one class); the study flies it end to end in
test_executors.py's tiny study and test_demo_quick.py."""

import threading
import time

import pytest

from training.experiments import overlap


class Store:
    """``kept.fly_kept``'s stand-in: records each call's names and ``fresh``."""

    def __init__(self, monkeypatch, fail_on: str | None = None) -> None:
        self.calls: list[tuple[list[str], bool, int]] = []
        self.fail_on = fail_on
        self.threads: set[str] = set()
        monkeypatch.setattr(overlap, "fly_kept", self)

    def __call__(self, items, store, *, fresh, workers, progress, desc, executor):
        self.threads.add(threading.current_thread().name)
        names = [spec for _, spec, _ in items]
        if self.fail_on in names:
            raise RuntimeError(f"flight {self.fail_on} differs")
        self.calls.append((names, fresh, workers))
        return []


def _wait_for(cond, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not cond() and time.monotonic() < deadline:
        time.sleep(0.01)


def _items(recipe: str, j: int) -> list:
    return [({"recipe": recipe, "set": j, "task": t}, f"{recipe}{j}-{t}-{n}", None)
            for t in ("task1", "task2") for n in range(2)]  # fmt: skip


def test_each_trained_set_flies_task_by_task_and_only_the_first_write_is_fresh(
    monkeypatch, tmp_path
):
    store = Store(monkeypatch)
    ahead = overlap.EvalAhead(_items, tmp_path / "flights.json", fresh=True, executor=None)
    ahead.trained("bcpilot", 0)
    ahead.trained("bcpilot", 1)
    _wait_for(lambda: len(store.calls) == 4)
    assert ahead.finish() == 8
    flown = [n for names, _, _ in store.calls for n in names]
    assert flown == [n for _, n, _ in (_items("bcpilot", 0) + _items("bcpilot", 1))]
    assert [len(names) for names, _, _ in store.calls] == [2, 2, 2, 2]  # one task at a time
    assert [f for _, f, _ in store.calls] == [True, False, False, False]
    assert {w for _, _, w in store.calls} <= {1}  # one worker: the trainings keep the rest
    assert store.threads <= {"eval-ahead"}


def test_finish_leaves_the_sets_not_started_to_the_eval_stage(monkeypatch, tmp_path):
    """Once training is over the eval stage flies the rest with every worker: sets still
    queued then are not flown ahead."""
    store = Store(monkeypatch)
    ahead = overlap.EvalAhead(_items, tmp_path / "f.json", fresh=False, executor=None)
    ahead._stop.set()  # as finish() would, before the thread took the set
    ahead.trained("r", 0)
    assert ahead.finish() == 0 and store.calls == []


def test_a_failure_in_the_thread_is_raised_by_finish(monkeypatch, tmp_path):
    Store(monkeypatch, fail_on="r0-task1-0")
    ahead = overlap.EvalAhead(_items, tmp_path / "f.json", fresh=False, executor=None)
    ahead.trained("r", 0)
    _wait_for(lambda: ahead.error is not None)
    with pytest.raises(RuntimeError, match="differs"):
        ahead.finish()


def test_other_flights_go_to_their_own_store_fresh_once(monkeypatch, tmp_path):
    """The expert's row (needs no training) is added first, into its own store."""
    store = Store(monkeypatch)
    calls = []
    monkeypatch.setattr(overlap, "fly_kept", lambda items, path, **kw: calls.append(
        (path.name, kw["fresh"], len(items))))  # fmt: skip
    ahead = overlap.EvalAhead(_items, tmp_path / "flights.json", fresh=True, executor=None)
    ahead.add("expert row", _items("expert", 0), tmp_path / "expert_flights.json")
    ahead.trained("r", 0)
    _wait_for(lambda: len(calls) == 4)
    assert ahead.finish() == 8 and store.calls == []
    assert calls == [("expert_flights.json", True, 2), ("expert_flights.json", False, 2),
                     ("flights.json", True, 2), ("flights.json", False, 2)]  # fmt: skip
    assert ahead.wrote(tmp_path / "flights.json") and ahead.wrote(tmp_path / "expert_flights.json")
