# Issue 19, section 2: the sampling lever at the full tasks, on DEV seeds. The default
# recipe (bcpilot at batch 64, here under its ablation name bcpilot_batch64 so that this
# study reuses the trainings of configs/study/batch_ablation.yaml in the same run folder)
# against the same policies flown with AR(1) stick noise fitted to their residuals plus
# their mean residual (bcpilot_batch64_ar1_offset: `policy_of`, so it trains nothing),
# beside the expert flying the same evaluation flights; then the same two with a perception
# delay of 0.2 s (bcpilot_delay02: configs/train/ablation/preprocess_delay02.yaml, trained
# on its own; docs/likeness.md "Perception delay"). The dev sets of
# configs/study/batch_ablation.yaml (expert seeds 10500+, training 10500+, evaluation
# 11100+, DAgger 30000+); the report seeds are untouched.
# python -m training study --config configs/study/likeness_sampling_dev.yaml --run-dir runs/batch-ablation-dev
aircraft: f16
demo_task: task1
demo_flights: 6
demo_laps_per_flight: 1
sets: 3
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
  - name: bcpilot_batch64    # = configs/train/bcpilot.yaml, the default (batch 64)
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_batch64.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_batch64_ar1_offset
    policy_of: bcpilot_batch64
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_batch64.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
    sampling: {noise_scale: 1.0, offset: true}
  - name: bcpilot_delay02    # the default with a perception delay of 0.2 s (issue 19's reaction time; docs/likeness.md)
    preprocess_config: configs/train/ablation/preprocess_delay02.yaml
    train_config: configs/train/ablation/bcpilot_batch64.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_delay02_ar1_offset   # its own policies with the sampling lever
    policy_of: bcpilot_delay02
    preprocess_config: configs/train/ablation/preprocess_delay02.yaml
    train_config: configs/train/ablation/bcpilot_batch64.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
    sampling: {noise_scale: 1.0, offset: true}
