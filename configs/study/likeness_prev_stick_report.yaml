# Issue 19, section 2, on the REPORT seeds (K = 5 x N = 4, tasks 1-3): the previous stick as
# an input (configs/study/likeness_prev_stick_dev.yaml pointed to it on the dev seeds), the
# same two rows on the report seeds of configs/study/likeness_report.yaml (the same
# demonstrations, DAgger seeds and evaluation flights, so its rows compare with those of
# likeness_report, whose figures are in docs/likeness.md), beside the expert flying the same
# evaluation flights:
# - bcpilot_no_noise_prev: trained without the input noise, the stick flown at each frame
#   appended to its state (15 inputs; configs/train/preprocess_previous_stick.yaml);
# - bcpilot_no_noise_prev_ar1_offset: its policies flown with AR(1) stick noise fitted to
#   their residuals plus their mean residual (`policy_of`, so it trains nothing).
# Nothing here was tuned on these seeds.
# python -m training study --config configs/study/likeness_prev_stick_report.yaml --run-dir runs/prev-stick-report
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
  - name: bcpilot_no_noise_prev   # no input noise, the previous stick as input
    preprocess_config: configs/train/preprocess_previous_stick.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_no_noise_prev_ar1_offset   # its own policies with the candidate's sampling
    policy_of: bcpilot_no_noise_prev
    preprocess_config: configs/train/preprocess_previous_stick.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
    sampling: {noise_scale: 1.0, offset: true}
