# ABLATION (issue 18): warm-started DAgger rounds as a recipe change for speed. The default
# recipe (bcpilot: round 0 and both DAgger rounds each trained 100 epochs from scratch) against
# the same recipe whose rounds 1-2 train from the round before for 25 or 10 epochs
# (dagger.warm_start_epochs: `training train --init`, the learning-rate schedule going on from
# the rounds before), on the same demonstrations, DAgger flights' seeds and evaluation flights,
# and the expert on the same flights (the likeness section). Dev seeds only: the fresh dev sets
# of configs/study/batch_ablation.yaml; the report seeds are untouched. A warm row is adopted
# only if it still completes >= 95 % of every task (issue 18's rule for a change that alters
# numbers), and is judged beside the default on the likeness figures too (issue 19).
# python -m training study --config configs/study/warm_dagger_ablation.yaml --run-dir runs/warm-dagger-dev
# Flown 2026-12-25: 60/60 for the first three rows, but the 25-epoch row left the altitude band on task 3
# on another dev set (bench_default_k2n2_warm.yaml): not adopted (docs/training.md). The fourth row
# (the rate restarted) was added after: task 3 19/20, its paths the furthest from the pilot; not adopted.
aircraft: f16
demo_task: task1
demo_flights: 6
demo_laps_per_flight: 1
sets: 5
runs_per_task: 4
eval_tasks:
  - {task: task1, laps: 9}
  - {task: task2, laps: 9}
  - {task: task3, waypoints: 10}
seeds:
  dev:    {demo: 10500, train: 10500, eval: 11100, dagger: 30000}
  report: {demo: 20000, train: 20000, eval: 21000, dagger: 22000}
seed_range: dev
expert_row: true
recipes:
  - name: bcpilot            # the project default: every round from scratch, 100 epochs
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_warm25     # rounds 1-2 from the round before, 25 epochs each
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2, warm_start_epochs: 25}
  - name: bcpilot_warm10     # rounds 1-2 from the round before, 10 epochs each
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2, warm_start_epochs: 10}
  - name: bcpilot_warm25_restart   # rounds 1-2 from the round before, 25 epochs, the rate restarted at 0.01
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2, warm_start_epochs: 25, warm_start_lr: 0.01}
