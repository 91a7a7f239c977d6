# Issue 19, section 2, on DEV seeds: the texture of the candidate's stick noise.
# The candidate (bcpilot_no_noise_ar1_offset: trained without the input noise, flown with AR(1)
# stick noise fitted to its own residuals plus their mean; docs/likeness.md) moved its aileron
# 15 % more per frame than the expert on task 1 of configs/study/likeness_fit_dev.yaml, the
# window feature that told it from the expert best there (AUC 0.21). The fitted noise takes in
# the policy's own fitting error as well as the expert's tremor, so it is too large; a row
# flies the same policies with the noise at 0.85 (1 / 1.15, the measured excess), beside the
# candidate and the noise-free policies, with the expert flying the same flights; a last row
# scales the aileron's noise alone (at 0.85 on every axis the rudder's and the elevator's
# texture became the cues). The dev sets
# of configs/study/likeness_fit_dev.yaml; the report seeds are untouched.
# python -m training study --config configs/study/likeness_texture_dev.yaml --run-dir runs/batch-ablation-dev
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
  - name: bcpilot_no_noise_ar1_offset_s085   # the same, its stick noise at 0.85
    policy_of: bcpilot_no_noise
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
    sampling: {noise_scale: 0.85, offset: true}
  - name: bcpilot_no_noise_ar1_offset_ail085   # the aileron's noise alone at 0.85
    policy_of: bcpilot_no_noise
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
    sampling: {noise_scale: [0.85, 1.0, 1.0], offset: true}
