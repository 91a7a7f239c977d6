"""The flights of a DAgger round (``training.experiments.dagger``): which track each one
flies, and its spec.

By default every flight flies the demonstration task, ``laps_per_flight`` laps, one seed
after another. ``DaggerSettings.track`` sends them elsewhere: a task or a track file, and a
``random_turns`` track file (configs/tracks/train_random_turns.yaml) is drawn anew for each
flight, seeded by the flight's bridge seed, and written beside the round's flights.
``DaggerSettings.track_flights`` sends only the last flights of each round there, the
others flying the demonstration task as they would without it.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import yaml

from common.config import read_yaml
from common.trackfile import load_track

from . import evaluate

if TYPE_CHECKING:
    from .dagger import DaggerSettings


def flight_tracks(track: str, out_dir: Path, seeds: Sequence[int]) -> list[str]:
    """The track file each of a round's flights flies: ``track`` itself, or for a
    ``random_turns`` track file one copy per flight with the flight's seed as its draw,
    written to ``out_dir`` under a name that carries the seed and the template's digest
    (so a changed template is a new flight, never a kept one)."""
    path = evaluate.task_path(track)
    raw = read_yaml(path)
    if raw.get("generator") != "random_turns":
        return [path] * len(seeds)
    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()[:10]
    out = []
    for seed in seeds:
        spec = dict(raw, name=f"{raw.get('name', 'track')}_{seed}",
                    random_turns={**raw.get("random_turns", {}), "seed": int(seed)})  # fmt: skip
        dst = out_dir / f"track_{seed}_{digest}.yaml"
        text = yaml.safe_dump(spec, sort_keys=False)
        if not dst.is_file() or dst.read_text() != text:
            out_dir.mkdir(parents=True, exist_ok=True)
            tmp = dst.with_name(f".{dst.name}.tmp")
            tmp.write_text(text)
            tmp.replace(dst)
        load_track(dst)  # refuse a template that cannot be drawn, before anything flies
        out.append(str(dst))
    return out


def round_specs(
    settings: DaggerSettings, pilot: str, task: str, out_dir: Path, *, aircraft: str,
    seed0: int, bridge_config: str | None,
) -> list[evaluate.EpisodeSpec]:  # fmt: skip
    """Round r's flights: ``flights_per_round`` seeds from ``seed0``, on the settings'
    track (default ``task``; with ``track_flights``, only the last ones), each labelled by
    the shadow."""
    seeds = [seed0 + f for f in range(settings.flights_per_round)]
    if settings.track_flights is None:  # every flight alike
        tracks = flight_tracks(settings.track or task, out_dir, seeds)
        wps = [settings.waypoints_per_flight] * len(seeds)
    else:  # the first ones on the task, as without a track; the last track_flights on it
        n_task = len(seeds) - settings.track_flights
        tracks = [evaluate.task_path(task)] * n_task
        tracks += flight_tracks(settings.track, out_dir, seeds[n_task:])
        wps = [None] * n_task + [settings.waypoints_per_flight] * settings.track_flights
    specs = []
    for f, (seed, track, wp) in enumerate(zip(seeds, tracks, wps, strict=True)):
        (spec,) = evaluate.evaluation_specs(
            pilot=pilot, task=track, out_dir=out_dir, aircraft=aircraft, runs=1, seed0=seed,
            laps=None if wp else settings.laps_per_flight, waypoints=wp,
            prefix="dagger_", bridge_config=bridge_config,
        )  # fmt: skip
        specs.append(replace(spec, name=f"dagger_{f:02d}", shadow=settings.shadow))
    return specs
