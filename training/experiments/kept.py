"""Work kept between runs: when an experiment stage may keep what an earlier run made.

Every piece of work (a set of demonstration flights, a dataset, a training, one
evaluation flight) is named by a **key**: a digest of its inputs (the command or
flight spec, and the content of every file it reads). A piece whose recorded key
matches and whose outputs exist is kept; anything else is done again. So an
interrupted ``training study`` or ``training demo`` resumes where it stopped, an
edited config is new work, and ``--fresh`` redoes everything.

Two records carry the keys:

- a **mark** file beside a step's outputs (``{"key": ..., ...}``), written after the
  step succeeded (``is_kept`` / ``keep``);
- a **flight store** (``flights.json``) holding one record per flight with its key,
  saved as the flights land, so a pool stopped halfway keeps what it finished
  (``fly_kept``).
"""

from __future__ import annotations

import hashlib
import json
import logging
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path

from common.errors import BcpilotError
from common.jsonio import read_json, write_json_atomic

from . import evaluate
from .executors import ExecutorConfig, check_paths
from .rollout import EXIT_LINK_LOST

log = logging.getLogger("training.experiments.kept")


def key(obj) -> str:
    """A stable digest of JSON-able inputs (what decides whether work can be kept). Every
    string naming a YAML file stands for the file's content, so an edited config is new
    work and a moved one is not."""
    return hashlib.sha256(
        json.dumps(contents(obj), sort_keys=True, default=str).encode()
    ).hexdigest()[:16]


def contents(obj):
    """``obj`` with every existing YAML file named in it replaced by its content's digest."""
    if isinstance(obj, dict):
        return {k: contents(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [contents(v) for v in obj]
    if isinstance(obj, str) and obj.endswith((".yaml", ".yml")) and Path(obj).is_file():
        return "yaml:" + file_sha(Path(obj))
    return obj


def file_sha(path: str | Path) -> str:
    """The digest of a file's bytes ("" where there is no file)."""
    path = Path(path)
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16] if path.is_file() else ""


def is_kept(mark: Path, work_key: str, outputs: Sequence[Path], *, fresh: bool = False) -> bool:
    """Whether a step recorded in ``mark`` was done with ``work_key`` and its outputs exist."""
    if fresh or not mark.is_file() or not all(Path(p).is_file() for p in outputs):
        return False
    try:
        return read_json(mark).get("key") == work_key
    except (OSError, ValueError):  # a damaged mark is no record: the work is done again
        log.warning("%s: unreadable; its step runs again", mark)
        return False


def keep(mark: Path, work_key: str, **extra) -> None:
    """Record that the step behind ``mark`` finished with ``work_key`` (after its outputs)."""
    write_json_atomic(mark, {"key": work_key, **extra})


#: The companion's exit code when the vehicle's heartbeat is lost. Against our own bridge
#: on this machine that says the machine was too busy for the lockstep (or the bridge
#: died), not how the pilot flew: such a flight is flown once more at once, and a stored
#: one is not kept.
LINK_LOST = EXIT_LINK_LOST


def flight_key(spec: evaluate.EpisodeSpec) -> str:
    """A flight's key: its spec and the content of the policy file it flies (if any)."""
    return key([asdict(spec), file_sha(spec.pilot.removeprefix("bc:"))])


def fly_kept(
    items: Sequence[tuple[dict, evaluate.EpisodeSpec, object]],
    store: Path,
    *,
    fresh: bool = False,
    unflyable: dict[int, dict] | None = None,
    workers: int | None = None,
    desc: str = "flights",
    progress: bool = True,
    executor: ExecutorConfig | None = None,
) -> list[dict]:
    """Fly every ``(where, spec, expert trajectory)`` item whose key the ``store`` does
    not hold yet (``flight_key``); return one record per item, ``{**where, **result, "key": key}``.

    ``unflyable`` gives the records of items that cannot be flown (by item index).
    Each finished flight is written to ``store`` at once (every fifth, and the last), so
    an interrupted pool resumes from it. Flights the store holds that these items do not
    ask for stay in it under ``other_flights``, so a later run that asks again keeps them;
    ``flights`` lists exactly these items' records, in order. A flight that lost the link
    to its bridge (``LINK_LOST``) is flown once more at once and is never kept."""
    unflyable = unflyable or {}
    keys = [flight_key(spec) for _, spec, _ in items]
    stored = {} if fresh or not store.is_file() else read_json(store)
    old = {f.get("key"): f for f in stored.get("flights", []) + stored.get("other_flights", [])}
    usable = {k: f for k, f in old.items() if f.get("exit_code") != LINK_LOST}
    if len(usable) < len(old):
        log.warning("%s: %d stored flight(s) lost the link to their own bridge (a machine too "
                    "busy, not the pilot): not kept, flown again", store, len(old) - len(usable))  # fmt: skip
        old = usable
    todo = [i for i, k in enumerate(keys) if k not in old and i not in unflyable]
    if len(todo) < len(items):
        log.info("%s: %d of %d flights already flown with the same spec and policy: kept",
                 store, len(items) - len(todo) - len(unflyable), len(items))  # fmt: skip
    current = set(keys)
    others = [f for k, f in old.items() if k not in current]
    done: dict[int, dict] = {}

    def fly(idx: list[int]) -> dict[int, dict]:
        """Fly items ``idx``; every finished flight is on disk at once (every fifth, and
        the last), so an interrupted stage resumes from it."""

        def save_progress(n: int, record: dict) -> None:
            done[idx[n]] = record
            if (n + 1) % 5 == 0 or n + 1 == len(idx):
                kept = [{**items[i][0], **old[keys[i]], "key": keys[i]}
                        for i in range(len(items)) if keys[i] in old]  # fmt: skip
                fresh_ = [{**items[i][0], **r, "key": keys[i]} for i, r in done.items()]
                write_json_atomic(store, {"flights": [], "other_flights": others + kept + fresh_})

        runs = evaluate.run_many(
            [items[i][1] for i in idx],
            expert_xyz_m=[items[i][2] for i in idx],
            workers=workers,
            desc=desc,
            progress=progress,
            on_result=save_progress,
            executor=executor,
        ) if idx else []  # fmt: skip
        return dict(zip(idx, runs, strict=True))

    new = fly(todo)
    again = [i for i, r in new.items() if r.get("exit_code") == LINK_LOST]
    if again:
        log.warning("%d flight(s) lost the link to their own bridge (a machine too busy, not "
                    "the pilot): flying them once more: %s", len(again),
                    ", ".join(items[i][1].name for i in again))  # fmt: skip
        new.update(fly(again))
    new.update(unflyable)
    flights = [
        {**where, **(new[i] if i in new else old[keys[i]]), "key": keys[i]}
        for i, (where, _, _) in enumerate(items)
    ]
    write_json_atomic(store, {"flights": flights, "other_flights": others})
    check_paths(flights, desc)  # kept ones too: a stored mismatch fails every rerun
    return flights


def stored_flights(
    items: Sequence[tuple[dict, evaluate.EpisodeSpec, object]],
    store: Path,
    *,
    unflyable: dict[int, dict] | None = None,
    what: str = "flights",
) -> list[dict]:
    """The records ``fly_kept`` returns for ``items``, read from ``store`` without flying:
    each item's stored flight, found by its key among ``flights`` and ``other_flights``
    (a run folder shared by several configs holds other configs' flights too, and the last
    stage that flew there decides which are ``flights``). ``unflyable`` gives the records of
    items that cannot be flown; any other item the store lacks is a clear error."""
    unflyable = unflyable or {}
    stored = read_json(store) if store.is_file() else {}
    old = {f.get("key"): f for f in stored.get("flights", []) + stored.get("other_flights", [])}
    out, missing = [], []
    for i, (where, spec, _) in enumerate(items):
        k = flight_key(spec)
        if i in unflyable:
            out.append({**where, **unflyable[i], "key": k})
        elif k in old:
            out.append({**where, **old[k], "key": k})
        else:
            missing.append(spec.name)
    if missing:
        raise BcpilotError(
            f"{store}: {len(missing)} of {len(items)} {what} of this config not flown yet "
            f"(first: {', '.join(missing[:3])}); run the stage that flies them first"
        )
    return out


def json_kept(path: Path, work_key: str, make: Callable[[], dict], *, fresh: bool = False) -> dict:
    """The JSON record at ``path`` where it was made with ``work_key``; otherwise ``make()``,
    written there (atomically) with the key."""
    if is_kept(path, work_key, [], fresh=fresh):
        log.info("%s: already made from the same inputs: kept", path)
        return read_json(path)
    record = {**make(), "key": work_key}
    write_json_atomic(path, record)
    return record


def step_kept(
    mark: Path, work_key: str, outputs: Sequence[Path], do: Callable[[], None], *,
    fresh: bool = False, what: str = "",
) -> bool:  # fmt: skip
    """Run ``do`` unless ``mark`` records ``work_key`` and ``outputs`` exist; then record it.
    Returns whether the earlier work was kept."""
    if is_kept(mark, work_key, outputs, fresh=fresh):
        log.info("%s: already done with the same inputs: kept", what or mark.parent)
        return True
    do()
    keep(mark, work_key)
    return False
