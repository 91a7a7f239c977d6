# Issue 19, section 2, on DEV seeds: a stick noise whose size follows the state. The best row
# (bcpilot_no_noise_rt1_delay02 with the candidate's sampling: docs/likeness.md) adds AR(1) noise of
# one size per axis, fitted to the policy's residuals on its set's demonstrations. Those residuals
# are not equally large everywhere (the aileron's about 0.063 in steady flight, the expert's own
# tremor, up to about 0.17 while the aircraft rolls fast), so one size is too large in calm flight
# and too small in the manoeuvres. The new row flies the same trained 0.2 s policies with the noise
# sized by the state, its log variance fitted by likelihood to the same residuals (sampling:
# noise_state, `training export --noise-state`, flightmath.noise_scale), beside the 0.2 s rows
# re-flown (kept) in the same run: the dev sets, seeds, DAgger seeds and evaluation flights of
# likeness_delay_jitter_dev.yaml, and the expert on the same flights; the report seeds are untouched.
# The last row adds the delay drawn every frame in 0.2-0.3 s (likeness_delay_jitter_dev.yaml), which
# brought task 2 nearer the pilot and task 1 further; the noise sized by the state did the opposite.
# python -m training study --config configs/study/likeness_state_noise_dev.yaml --run-dir runs/delay-jitter-dev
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
