# Issue 19, section 2, on the REPORT seeds (K = 5 x N = 4, tasks 1-3): the default recipe
# (bcpilot, kept from `python -m training study --config configs/study/default.yaml --recipes
# bcpilot --run-dir runs/study-report-b64`) beside the candidate the dev seeds pointed to
# (configs/study/likeness_fit_dev.yaml, docs/likeness.md "Training without the input noise"):
# - bcpilot_no_noise: the same recipe trained without the input noise
#   (configs/train/ablation/bcpilot_b64_no_noise.yaml);
# - bcpilot_no_noise_ar1_offset: its policies flown with AR(1) stick noise fitted to their
#   residuals plus their mean residual (`policy_of`, so it trains nothing);
# and the expert flying the same evaluation flights. Nothing here was tuned on these seeds.
# python -m training study --config configs/study/likeness_report.yaml --run-dir runs/study-report-b64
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
expert_row: true
recipes:
  - name: bcpilot            # the project default (configs/study/default.yaml)
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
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
