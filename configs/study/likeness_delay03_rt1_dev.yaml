# Issue 19, section 2, on DEV seeds: the perception delay's trade-off curve on the best row.
# The best row (bcpilot_no_noise_rt1 with the candidate's sampling) was flown with a perception
# delay of 0.2 s (configs/study/likeness_delay_rt1_dev.yaml; docs/likeness.md "A perception
# delay on the best row"), the lower end of the synthetic expert's reaction delay (0.2-0.3 s).
# This adds its far point, 0.3 s (configs/train/ablation/preprocess_delay03.yaml: the upper
# end, where some labels answer a state newer than the one paired with them), beside the rows
# without the delay and with 0.2 s, re-trained and re-flown in the same run (the curve's three
# points: python -m training likeness-curve, docs/likeness.md), the same dev sets, seeds,
# DAgger seeds and evaluation flights as likeness_delay_rt1_dev.yaml, and the expert on the
# same flights; the report seeds are untouched. And one more lever on the 0.2 s row: no mirrored twins
# (configs/train/ablation/preprocess_delay02_no_mirror.yaml: the expert's texture is not the
# same both ways, and mirroring forces the clone's to be).
# python -m training study --config configs/study/likeness_delay03_rt1_dev.yaml --run-dir runs/mixed-tracks-dev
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
  - name: bcpilot_no_noise_rt1_delay03   # the same, trained on and flying with the state of 0.3 s ago
    preprocess_config: configs/train/ablation/preprocess_delay03.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_rt1_delay03_ar1_offset   # and the candidate's sampling (a noise fitted to the delayed policy's residuals)
    policy_of: bcpilot_no_noise_rt1_delay03
    preprocess_config: configs/train/ablation/preprocess_delay03.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true}
  - name: bcpilot_no_noise_rt1_delay02_no_mirror   # the 0.2 s row without the mirrored twins
    preprocess_config: configs/train/ablation/preprocess_delay02_no_mirror.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_rt1_delay02_no_mirror_ar1_offset   # and the candidate's sampling (a noise fitted to the delayed policy's residuals)
    policy_of: bcpilot_no_noise_rt1_delay02_no_mirror
    preprocess_config: configs/train/ablation/preprocess_delay02_no_mirror.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true}
