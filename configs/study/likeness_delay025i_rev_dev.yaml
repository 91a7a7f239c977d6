# Issue 19, section 2, on DEV seeds: task 3's steep reversals (docs/likeness.md, "A zig-zag of
# random turns"). Every row on the 0.25 s network loses task 3's path with the noise (d-bar tau*
# ratio 1.83-1.97 on these seeds, 2.11-2.14 on the report seeds) and varies its pitch more than
# the pilot there even deterministic; its level-flight gains are the expert's, so the lever is
# the data of the reversals: the one random-turn DAgger flight a round flies
# configs/tracks/train_reversing_turns.yaml (the same draws of turn sizes and legs, every turn
# reversing the last, as all of task 3's do) instead of train_random_turns.yaml (half of them
# reversing). The one-flight rows of likeness_delay025i_rt2_dev.yaml are kept from the same run
# folder (the same commands and data); the same dev sets, seeds, DAgger seeds and evaluation
# flights, the expert on the same flights; the report seeds untouched.
# python -m training study --config configs/study/likeness_delay025i_rev_dev.yaml --run-dir runs/delay025i-rt2-dev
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
  - name: bcpilot_no_noise_rev1_delay025i   # the lever: that flight on a zig-zag of random turns
    preprocess_config: configs/train/ablation/preprocess_delay025i.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_reversing_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_rev1_delay025i_ar1_offset   # and the candidate's sampling
    policy_of: bcpilot_no_noise_rev1_delay025i
    preprocess_config: configs/train/ablation/preprocess_delay025i.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_reversing_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true}
  - name: bcpilot_no_noise_rev1_delay025i_ar1s_offset   # the same noise, sized by the state
    policy_of: bcpilot_no_noise_rev1_delay025i
    preprocess_config: configs/train/ablation/preprocess_delay025i.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_reversing_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true, noise_state: true}
