# Issue 19, section 2, on DEV seeds: task 3's path. Every row so far dives and rolls out late
# in the zig-zag's late turns, where each turn reverses the last one, a state the task-1
# demonstrations and DAgger flights (72-deg turns, always to the right; mirrored, always to
# the left) never reach (docs/likeness.md, "What is left"). Lever: the DAgger rounds' flights
# on a training track instead of task 1, a new draw for each flight of
# configs/tracks/train_random_turns.yaml (10 waypoints, turns of 10-80 deg to either side,
# legs of 10-20 km; never an evaluation track), labelled by the shadow expert as before; the
# demonstrations stay the paper's (task 1). On the best base measured (the previous stick, no
# input noise; configs/study/likeness_prev_stick_dev.yaml), flown deterministic and with the
# candidate's sampling, beside that base re-flown and the expert on the same flights. The dev
# sets of likeness_prev_stick_dev (the same demonstrations and evaluation flights).
# python -m training study --config configs/study/likeness_random_tracks_dev.yaml --run-dir runs/random-tracks-dev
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
  - name: bcpilot_no_noise_prev   # the base: no input noise, the previous stick as input
    preprocess_config: configs/train/preprocess_previous_stick.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_no_noise_prev_ar1_offset   # its policies with the candidate's sampling
    policy_of: bcpilot_no_noise_prev
    preprocess_config: configs/train/preprocess_previous_stick.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
    sampling: {noise_scale: 1.0, offset: true}
  - name: bcpilot_no_noise_prev_rt   # the base, its DAgger flights on random-turn tracks
    preprocess_config: configs/train/preprocess_previous_stick.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_prev_rt_ar1_offset   # and the candidate's sampling
    policy_of: bcpilot_no_noise_prev_rt
    preprocess_config: configs/train/preprocess_previous_stick.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true}
