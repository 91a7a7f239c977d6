"""Evaluation flights while the study still trains (issue 18, lever 7).

The train stage runs one job per demonstration set, as many at once as there are
cores; its last wave holds fewer jobs than cores (five sets on two cores: the fifth
trains alone), and a core idles. ``EvalAhead`` fills it: as each set's policy lands,
a background thread flies that set's evaluation flights, one task at a time, with one
worker, into the eval stage's own flight store (``kept.fly_kept``). The expert's row (the
same flights flown by the expert, which needs no training) is queued first (``add``). The
eval stage then finds them kept and flies only the rest, with every worker.

Only in-process flights overlap (``ExecutorConfig.flights``): they run on a virtual
clock, so a core shared with a training cannot make one time out; a lockstep flight
over MAVLink could. The flights are the same specs either way (the same seeds, the
same policy file), so overlapping changes when they fly, never what they give.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from pathlib import Path

from .kept import fly_kept

log = logging.getLogger("training.experiments.overlap")


class EvalAhead:
    """Fly each trained set's evaluation items in the background (module docstring)."""

    def __init__(
        self,
        items_of: Callable[[str, int], list],
        store: Path,
        *,
        fresh: bool,
        executor,
    ) -> None:
        """``items_of(recipe, set)``: that set's ``(where, spec, expert)`` items."""
        self.items_of, self.store, self.executor = items_of, store, executor
        self._fresh = fresh  # each store's first write starts it afresh; later ones keep it
        self._written: set[Path] = set()
        self._queue: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        self.error: BaseException | None = None
        self.flown = 0
        self._thread = threading.Thread(target=self._run, name="eval-ahead", daemon=True)
        self._thread.start()

    def trained(self, recipe: str, j: int) -> None:
        """``recipe``'s set ``j`` has its policy: its flights may fly."""
        self._queue.put((f"{recipe} set {j}", lambda: self.items_of(recipe, j), self.store))

    def add(self, label: str, items: list, store: Path) -> None:
        """Other flights that may fly now (``items`` into ``store``)."""
        self._queue.put((label, lambda: items, store))

    def wrote(self, store: Path) -> bool:
        """Whether flights were flown ahead into ``store`` (the eval stage keeps them)."""
        return store in self._written

    def finish(self) -> int:
        """Stop after the task in flight; the number of flights flown ahead. Re-raises what
        failed in the thread (a path check that differed, say)."""
        self._stop.set()
        self._queue.put(None)
        self._thread.join()
        if self.error is not None:
            raise self.error
        return self.flown

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                item = self._queue.get()
                if item is None:
                    return
                label, items_fn, store = item
                items = items_fn()
                tasks = list(dict.fromkeys(where["task"] for where, _, _ in items))
                for task in tasks:
                    if self._stop.is_set():
                        return
                    chunk = [it for it in items if it[0]["task"] == task]
                    fly_kept(chunk, store, fresh=self._fresh and store not in self._written,
                             workers=1, progress=False, desc=f"flights ahead ({label} {task})",
                             executor=self.executor)  # fmt: skip
                    self._written.add(store)
                    self.flown += len(chunk)
        except BaseException as exc:  # noqa: BLE001 - handed to the caller by finish()
            self.error = exc
