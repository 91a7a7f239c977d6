"""Stand-ins for tests of one function of the DAgger loop and the study's commands: flights
that leave an empty tlog (``evaluate.run_many`` replaced), and a study set whose
demonstrations are on record, for the training commands it would run."""

from collections.abc import Callable
from pathlib import Path


def fake_flights(on_flight: Callable | None = None) -> Callable:
    """A replacement for ``evaluate.run_many``: each spec "flies" to a completed record with a
    tlog of a few bytes; ``on_flight(spec)`` is called for each, in order."""

    def run_many(specs, **_kw):
        out = []
        for s in specs:
            tlog = Path(s.out_dir) / f"{s.name}.tlog"
            tlog.parent.mkdir(parents=True, exist_ok=True)
            tlog.write_bytes(b"log")
            if on_flight is not None:
                on_flight(s)
            out.append({"name": s.name, "seed": s.seed, "completed": True, "waypoints_passed": 5,
                        "d_bar_m": 50.0, "failure": None, "tlog": str(tlog)})  # fmt: skip
        return out

    return run_many


def set0_train_commands(tmp_path: Path, cfg) -> list[list[str]]:
    """The training commands of ``cfg``'s first recipe for set 0, its demonstrations on record
    as one completed flight (``a.tlog``) in a study folder at ``tmp_path``."""
    from training.experiments.study import StudyDir, train_commands

    sd = StudyDir(tmp_path)
    demos = sd.demos(cfg.recipes[0], 0)
    demos.mkdir(parents=True, exist_ok=True)
    (demos / "demos.json").write_text('{"runs": [{"tlog": "a.tlog", "completed": true}]}')
    return train_commands(cfg, sd, cfg.recipes[0], 0)
