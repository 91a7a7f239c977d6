# Issue 19, section 2, on DEV seeds: two levers on what the clone learns, at the full tasks.
# The default recipe (bcpilot at batch 64, under its ablation name bcpilot_batch64 so that this
# study reuses the trainings of configs/study/batch_ablation.yaml in the same run folder)
# against:
# - bcpilot_notremor (lever 1 as a study row): its DAgger rounds labelled by the expert's
#   whole path without its tremor (`dagger.shadow: expert:no-tremor`; docs/likeness.md,
#   "What the clone's labels carry");
# - bcpilot_no_noise: trained without the input noise, which drowns the altitude signal
#   (configs/train/ablation/bcpilot_b64_no_noise.yaml; docs/likeness.md), and its policies
#   flown with AR(1) stick noise fitted to their residuals plus their mean residual
#   (bcpilot_no_noise_ar1_offset: `policy_of`, so it trains nothing);
# beside the expert flying the same evaluation flights. The dev sets of
# configs/study/batch_ablation.yaml (expert seeds 10500+, training 10500+, evaluation 11100+,
# DAgger 30000+); the report seeds are untouched.
# python -m training study --config configs/study/likeness_fit_dev.yaml --run-dir runs/batch-ablation-dev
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
  - name: bcpilot_notremor   # DAgger labels: the expert's delay and hand lag, without its tremor
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_batch64.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2, shadow: "expert:no-tremor"}
  - name: bcpilot_no_noise   # the default without the training-time input noise
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_no_noise_ar1_offset   # its own policies with the sampling lever
    policy_of: bcpilot_no_noise
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
    sampling: {noise_scale: 1.0, offset: true}
