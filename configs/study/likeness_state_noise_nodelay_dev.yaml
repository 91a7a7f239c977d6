# Issue 19, section 2, on DEV seeds: the stick noise sized by the state (sampling: noise_state;
# docs/likeness.md "A noise sized by the state") on the other candidate, the row without the
# perception delay (bcpilot_no_noise_rt1 with the candidate's sampling: the best report-seed paths),
# beside that row, trained and flown again from scratch: the dev sets, seeds, DAgger seeds and
# evaluation flights of likeness_delay03_rt1_dev.yaml, and the expert on the same flights; the
# report seeds are untouched.
# python -m training study --config configs/study/likeness_state_noise_nodelay_dev.yaml --run-dir runs/state-noise-nodelay-dev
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
  - name: bcpilot_no_noise_rt1_ar1s_offset   # the same noise, sized by the state
    policy_of: bcpilot_no_noise_rt1
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true, noise_state: true}
