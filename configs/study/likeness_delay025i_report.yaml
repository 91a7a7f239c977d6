# Issue 19, section 2, on the REPORT seeds (K = 5 x N = 4, tasks 1-3): a perception delay between
# two frames (docs/likeness.md, "A delay between two frames"): the policy trained on and flying with
# the state of 0.25 s ago, interpolated between the frames of 0.2 and 0.3 s ago
# (configs/train/ablation/preprocess_delay025i.yaml), deterministic and with the two sampling rows,
# which on the dev seeds (likeness_delay025i_dev.yaml) gave the lowest AUC measured (pooled 0.75 and
# 0.72) and 14 of 18 goals; beside the 0.2 s rows of likeness_state_noise_report.yaml, kept in the
# same run: the seeds, demonstrations and evaluation flights of likeness_delay_rt1_report.yaml, and
# the expert on the same flights.
# python -m training study --config configs/study/likeness_delay025i_report.yaml --run-dir runs/state-noise-report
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
  - name: bcpilot_no_noise_rt1_delay025i   # trained on and flying with the state of 0.25 s ago, between two frames
    preprocess_config: configs/train/ablation/preprocess_delay025i.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_rt1_delay025i_ar1_offset   # and the candidate's sampling
    policy_of: bcpilot_no_noise_rt1_delay025i
    preprocess_config: configs/train/ablation/preprocess_delay025i.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true}
  - name: bcpilot_no_noise_rt1_delay025i_ar1s_offset   # the same noise, sized by the state
    policy_of: bcpilot_no_noise_rt1_delay025i
    preprocess_config: configs/train/ablation/preprocess_delay025i.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true, noise_state: true}
