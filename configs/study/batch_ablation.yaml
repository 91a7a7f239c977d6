# ABLATION (issue 18): the training batch as a recipe change for speed. The default recipe
# (bcpilot: DAgger, an ensemble of 5, batch 16) against the same recipe trained at batch 64
# and at batch 256 (configs/train/ablation/bcpilot_batch*.yaml), on the same demonstrations,
# DAgger flights' seeds and evaluation flights. Dev seeds only: the fresh dev sets of
# configs/study/dev_fresh.yaml (expert seeds 10500+, training 10500+, evaluation 11100+,
# DAgger 30000+); the report seeds are untouched. A faster batch is adopted only if it still
# completes >= 95 % of every task (issue 18's rule for a change that alters numbers).
# python -m training study --config configs/study/batch_ablation.yaml --sets 3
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
expert_row: false
recipes:
  - name: bcpilot            # the project default until 2026-12-18 (batch 16), as measured
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_batch16.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_batch64    # the same at batch 64 (4x fewer optimiser steps): adopted, the default since 2026-12-18
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_batch64.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_batch256   # the same at batch 256 (16x fewer optimiser steps)
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_batch256.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
