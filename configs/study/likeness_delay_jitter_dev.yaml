# Issue 19, section 2, on DEV seeds: a perception delay that varies as the pilot's does.
# The synthetic expert draws its reaction delay afresh for every decision, uniformly in 0.2-0.3 s,
# and acts on the frame nearest that long ago: at 10 Hz the state of 0.2 s or of 0.3 s ago, about
# half the time each. The best row (bcpilot_no_noise_rt1_delay02 with the candidate's sampling:
# docs/likeness.md) sees the state of 0.2 s ago every frame. These rows fly the same trained 0.2 s
# policies with the delay drawn every frame in 0.2-0.3 s by the expert's rule (sampling:
# delay_range_s, `training export --delay-range 0.2 0.3`, flightmath.delay.JitteredDelayLine),
# without and with the stick noise, beside the 0.2 s rows re-flown in the same run; the same dev
# sets, seeds, DAgger seeds and evaluation flights as likeness_delay03_rt1_dev.yaml, and the expert
# on the same flights; the report seeds are untouched.
# python -m training study --config configs/study/likeness_delay_jitter_dev.yaml --run-dir runs/delay-jitter-dev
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
  - name: bcpilot_no_noise_rt1_delay02_jitter   # the same network, the delay drawn every frame in 0.2-0.3 s
    policy_of: bcpilot_no_noise_rt1_delay02
    preprocess_config: configs/train/ablation/preprocess_delay02.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise: false, delay_range_s: [0.2, 0.3]}
  - name: bcpilot_no_noise_rt1_delay02_ar1_offset_jitter   # and the candidate's sampling
    policy_of: bcpilot_no_noise_rt1_delay02
    preprocess_config: configs/train/ablation/preprocess_delay02.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true, delay_range_s: [0.2, 0.3]}
