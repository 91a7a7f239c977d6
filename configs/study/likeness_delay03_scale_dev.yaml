# Issue 19, section 2, on DEV seeds: the 0.3 s perception delay with a smaller stick noise.
# At 0.3 s (configs/study/likeness_delay03_rt1_dev.yaml, docs/likeness.md "The delay's curve")
# the clone's aileron moved 1.5x the expert's per frame on every task (0.167 / 0.227 / 0.213
# against 0.110 / 0.145 / 0.138), but in the expert's ratio between the tasks (task 2 / task 1
# 1.36 against the expert's 1.32), which no row at 0 or 0.2 s had (1.02-1.09), and the
# deterministic 0.3 s row is smooth (0.003 / 0.005 / 0.059): the roughness is the noise, fitted
# to the delayed policy's larger residuals. These rows fly the same trained 0.3 s policies with
# the AR(1) noise scaled by 0.5, 0.65 and 0.8 (the expert's texture over the 0.3 s row's, task
# by task, is 0.64-0.66: a choice made on these dev flights, to be judged on the report seeds),
# the same dev sets, seeds, DAgger seeds and evaluation flights as likeness_delay03_rt1_dev.yaml,
# and the expert on the same flights; the report seeds are untouched. The last row scales the
# aileron's noise alone (added after the first three rows flew: their first cues were a rudder and
# an elevator calmer than the expert's).
# python -m training study --config configs/study/likeness_delay03_scale_dev.yaml --run-dir runs/delay03-scale-dev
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
  - name: bcpilot_no_noise_rt1_delay03   # trained on and flying with the state of 0.3 s ago
    preprocess_config: configs/train/ablation/preprocess_delay03.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_rt1_delay03_ar1_offset_s050   # the candidate's sampling, its noise scaled by 0.5
    policy_of: bcpilot_no_noise_rt1_delay03
    preprocess_config: configs/train/ablation/preprocess_delay03.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 0.5, offset: true}
  - name: bcpilot_no_noise_rt1_delay03_ar1_offset_s065   # the candidate's sampling, its noise scaled by 0.65
    policy_of: bcpilot_no_noise_rt1_delay03
    preprocess_config: configs/train/ablation/preprocess_delay03.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 0.65, offset: true}
  - name: bcpilot_no_noise_rt1_delay03_ar1_offset_s080   # the candidate's sampling, its noise scaled by 0.8
    policy_of: bcpilot_no_noise_rt1_delay03
    preprocess_config: configs/train/ablation/preprocess_delay03.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 0.8, offset: true}
  - name: bcpilot_no_noise_rt1_delay03_ar1_offset_s065_aileron   # the same, the aileron's noise alone scaled by 0.65 (the scaled rows' first cues were the rudder and elevator: too calm)
    policy_of: bcpilot_no_noise_rt1_delay03
    preprocess_config: configs/train/ablation/preprocess_delay03.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: [0.65, 1.0, 1.0], offset: true}
