# Issue 19, section 2, on DEV seeds: task 3's path with the delay between two frames (docs/likeness.md,
# "A second random-turn flight"). On the report seeds the 0.25 s network (the lowest AUC measured,
# 0.74-0.78) lost task 3's path (d-bar tau* ratio 2.11-2.14 against 1.55-1.62 at 0.2 s), and one
# random-turn DAgger flight a round beside the two task-1 flights is what brought task 3's path
# close before (thirteenth session: 5.9 -> 2.0 on the dev seeds, 1.50 on the report seeds). The
# lever: a second random-turn flight a round (flights_per_round 4, track_flights 2), the two
# task-1 flights unchanged, beside the one-flight rows trained again in the same run (this
# machine has none of the earlier runs): deterministic, the candidate's sampling, the noise sized
# by the state; the dev sets, seeds, DAgger seeds and evaluation flights of
# likeness_delay025i_dev.yaml, and the expert on the same flights; the report seeds untouched.
# python -m training study --config configs/study/likeness_delay025i_rt2_dev.yaml --run-dir runs/delay025i-rt2-dev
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
  - name: bcpilot_no_noise_rt1_delay025i   # one random-turn flight a round (the nineteenth session's row)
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
  - name: bcpilot_no_noise_rt2_delay025i   # a second random-turn flight a round (the lever)
    preprocess_config: configs/train/ablation/preprocess_delay025i.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 4, laps_per_flight: 2, track_flights: 2,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_rt2_delay025i_ar1_offset   # and the candidate's sampling
    policy_of: bcpilot_no_noise_rt2_delay025i
    preprocess_config: configs/train/ablation/preprocess_delay025i.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 4, laps_per_flight: 2, track_flights: 2,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true}
  - name: bcpilot_no_noise_rt2_delay025i_ar1s_offset   # the same noise, sized by the state
    policy_of: bcpilot_no_noise_rt2_delay025i
    preprocess_config: configs/train/ablation/preprocess_delay025i.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 4, laps_per_flight: 2, track_flights: 2,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true, noise_state: true}
