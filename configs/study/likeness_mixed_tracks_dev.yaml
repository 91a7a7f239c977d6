# Issue 19, section 2, on DEV seeds: task 3's path without losing task 1's. DAgger flights on
# random-turn tracks alone (configs/study/likeness_random_tracks_dev.yaml) halved task 3's
# dive and brought its roll overshoot to the expert's, but flew task 1, the demonstrated task,
# wider than the expert (docs/likeness.md, "DAgger flights on random-turn tracks"). Lever:
# one random-turn flight per round BESIDE the base's two task-1 flights (`track_flights: 1`
# of `flights_per_round: 3`; the two task-1 flights are the base's own, the same seeds), so
# task 1's DAgger data is kept and the new states are added. On the candidate's base
# (bcpilot_no_noise: no input noise; the best report-seed row, with its sampling), flown
# deterministic and with the candidate's sampling, beside that base re-flown and the expert on
# the same flights. The dev sets of configs/study/likeness_texture_dev.yaml (the same
# demonstrations and evaluation flights); the report seeds are untouched.
# python -m training study --config configs/study/likeness_mixed_tracks_dev.yaml --run-dir runs/mixed-tracks-dev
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
  - name: bcpilot_no_noise   # the base: the default without the training-time input noise
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_no_noise_ar1_offset   # its policies with the candidate's sampling
    policy_of: bcpilot_no_noise
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
    sampling: {noise_scale: 1.0, offset: true}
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
