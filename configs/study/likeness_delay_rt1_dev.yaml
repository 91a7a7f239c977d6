# Issue 19, section 2, on DEV seeds: the texture of the pilot's closed loop. The expert's
# aileron moves 0.114 per frame clockwise (task 1) and 0.150 counter-clockwise (task 2), the
# same track mirrored; the best row's clone 0.131 and 0.130 (report seeds, docs/likeness.md
# "The figures on known pilots"): its texture is the noise added on a smooth policy, one size
# for both directions, while the expert's comes from its own loop (its roll damping answers
# the roll rate it saw 0.2-0.3 s ago). Lever: the best row (bcpilot_no_noise_rt1 with the
# candidate's sampling) with a perception delay of 0.2 s (configs/train/ablation/
# preprocess_delay02.yaml: each label paired with the state of 0.2 s earlier, the policy
# flying with that delay), so the policy can learn the answer to what the pilot saw then.
# Beside the same base rows (kept: the dev run of likeness_mixed_tracks_dev.yaml), the same
# demonstrations, evaluation flights and expert row; the report seeds are untouched.
# python -m training study --config configs/study/likeness_delay_rt1_dev.yaml --run-dir runs/mixed-tracks-dev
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
  - name: bcpilot_no_noise_rt1   # the base's two task-1 DAgger flights + one random-turn flight
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_rt1_ar1_offset   # and the candidate's sampling
    policy_of: bcpilot_no_noise_rt1
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true}
  - name: bcpilot_no_noise_rt1_delay02   # the same, trained on and flying with the state of 0.2 s ago
    preprocess_config: configs/train/ablation/preprocess_delay02.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_rt1_delay02_ar1_offset   # and the candidate's sampling (a noise fitted to the delayed policy's residuals)
    policy_of: bcpilot_no_noise_rt1_delay02
    preprocess_config: configs/train/ablation/preprocess_delay02.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true}
