# The reliability study (python -m training study; a stage of make demo).
# K = 5 independent demonstration sets (six expert laps each, flown as in the demo) x
# N = 4 evaluation seeds per task. Seeds: `report` for the figures (the default here),
# `dev` for tuning (python -m training study --seeds dev). The two ranges are disjoint,
# and disjoint from the single-set demo's seeds (demonstrations 0-1, evaluation 1000+).
aircraft: f16
demo_task: task1
demo_flights: 2
demo_laps_per_flight: 3
sets: 5
runs_per_task: 4
eval_tasks:
  - {task: task1, laps: 9}
  - {task: task2, laps: 9}
  - {task: task3, waypoints: 10}
seeds:
  dev:    {demo: 10000, train: 10000, eval: 11000, dagger: 12000}
  report: {demo: 20000, train: 20000, eval: 21000, dagger: 22000}
seed_range: report
recipes:
  - name: paper              # the replication: the paper's demonstrations, preprocessing, training
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/paper.yaml
    demo_bridge_config: configs/bridge/eval.yaml
  - name: bcpilot            # the project default (docs/training.md, "The bcpilot recipe"; an ensemble of 5 since 2026-12-16)
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6          # six 1-lap flights: the paper's six laps, six starts
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}   # then 2 DAgger rounds, expert as shadow
