# Issue 19, section 2, on the REPORT seeds (K = 5 x N = 4, tasks 1-3): the stick noise sized by the
# state (sampling: noise_state; docs/likeness.md "A noise sized by the state"), which the dev seeds
# pointed to (configs/study/likeness_state_noise_dev.yaml: pooled AUC 0.84 -> 0.80, the d-bar-tau*
# ratios unchanged), beside the best report-seed row (bcpilot_no_noise_rt1_delay02 with the
# candidate's sampling) and its deterministic policy, trained and flown again here from scratch:
# the seeds, demonstrations and evaluation flights of likeness_delay_rt1_report.yaml, and the expert
# on the same flights. The last row adds the delay drawn every frame in 0.2-0.3 s, the dev seeds'
# row meeting the most goals (14 of 18: likeness_state_noise_dev.yaml). Nothing here was tuned on
# these seeds.
# python -m training study --config configs/study/likeness_state_noise_report.yaml --run-dir runs/state-noise-report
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
  - name: bcpilot_no_noise_rt1_delay02   # the best row's policy: trained on and flying with the state of 0.2 s ago
    preprocess_config: configs/train/ablation/preprocess_delay02.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_rt1_delay02_ar1_offset   # and the candidate's sampling
    policy_of: bcpilot_no_noise_rt1_delay02
    preprocess_config: configs/train/ablation/preprocess_delay02.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true}
  - name: bcpilot_no_noise_rt1_delay02_ar1s_offset   # the same noise, sized by the state
    policy_of: bcpilot_no_noise_rt1_delay02
    preprocess_config: configs/train/ablation/preprocess_delay02.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true, noise_state: true}
  - name: bcpilot_no_noise_rt1_delay02_ar1s_offset_jitter   # and the delay drawn every frame in 0.2-0.3 s
    policy_of: bcpilot_no_noise_rt1_delay02
    preprocess_config: configs/train/ablation/preprocess_delay02.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true, noise_state: true, delay_range_s: [0.2, 0.3]}
