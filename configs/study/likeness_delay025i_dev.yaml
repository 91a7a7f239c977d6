# Issue 19, section 2, on DEV seeds: a perception delay between two frames (docs/likeness.md, "A
# delay between two frames"). The expert with its roll damping gain set to the one the 0.2 s clone
# learnt (0.235 against 0.32) loses the texture of its stick on tasks 2-3 and its direction gap,
# as the clone does (configs/likeness/texture_sources_dev.yaml): the clone's learnt rate gain is low
# because its labels answer states older than the 0.2 s it sees (the expert's 0.2 or 0.3 s, half
# each, plus its hand), and a memoryless network folds the difference into less rate feedback; at
# 0.3 s it overshoots the other way (rougher than its pilot). The new rows train on and fly with the
# state of 0.25 s ago, the middle of the expert's delay, interpolated between the frames of 0.2 and
# 0.3 s ago (configs/train/ablation/preprocess_delay025i.yaml), deterministic and with the two
# sampling rows, beside the 0.2 s rows re-flown (kept) in the same run: the dev sets, seeds, DAgger
# seeds and evaluation flights of likeness_state_noise_dev.yaml, and the expert on the same flights;
# the report seeds are untouched.
# python -m training study --config configs/study/likeness_delay025i_dev.yaml --run-dir runs/delay-jitter-dev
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
  - name: bcpilot_no_noise_rt1_delay02   # trained on and flying with the state of 0.2 s ago
    preprocess_config: configs/train/ablation/preprocess_delay02.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_rt1_delay02_ar1_offset   # and the candidate's sampling (the best row)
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
