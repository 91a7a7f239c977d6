"""Facts about the paper's tasks, below both ``training`` and ``envs`` (issue 18, layout).

The task names and their track files, the bridge config of evaluation flights, and the two
distances that decide whether a pass reached its waypoint and whether a flight departed.
"""

from __future__ import annotations

from flightmath.metrics import ALT_BAND_M

#: A flight that strays this far from the waypoints' altitude has departed controlled
#: flight, even if it still passes waypoints by crossing their finish lines.
DEPARTURE_ALT_BAND_M = ALT_BAND_M
#: A pass reaches its waypoint when the minimum distance is within this, m. The paper's
#: policies passed 130-220 m away on average; a pass farther away is the sequencer's
#: finish-line crossing (``flightmath.sequencer``), so it is reported apart as a miss.
REACHED_M = 1000.0
#: Bridge config of evaluation flights: seeded initial-condition jitter, so runs differ by seed.
EVAL_BRIDGE_CONFIG = "configs/bridge/eval.yaml"
#: Task name -> track file, relative to the repository.
TASKS = {
    "task1": "configs/tracks/task1.yaml",
    "task2": "configs/tracks/task2.yaml",
    "task3": "configs/tracks/task3.yaml",
}
