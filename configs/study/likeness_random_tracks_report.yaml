# Issue 19, section 2, on the REPORT seeds (K = 5 x N = 4, tasks 1-3): the DAgger flights on
# random-turn training tracks (configs/tracks/train_random_turns.yaml, a new draw per flight;
# configs/study/likeness_random_tracks_dev.yaml measures the lever on the dev seeds) on the
# candidate of configs/study/likeness_report.yaml (trained without the input noise, flown with
# AR(1) stick noise fitted to its residuals plus their mean), the same demonstrations, DAgger
# seeds and evaluation flights as likeness_report, so its rows compare with that study's
# (docs/likeness.md), beside the expert flying the same evaluation flights. Nothing here was
# tuned on these seeds.
# python -m training study --config configs/study/likeness_random_tracks_report.yaml --run-dir runs/random-tracks-report
aircraft: f16
demo_task: task1
demo_flights: 2
demo_laps_per_flight: 3
sets: 5
runs_per_task: 4
eval_tasks:
  - {task: task1, laps: 9}
  - {task: task2, laps: 9}
  - {task: task3, waypoints: 10}
seeds:
  dev:    {demo: 10000, train: 10000, eval: 11000, dagger: 12000}
  report: {demo: 20000, train: 20000, eval: 21000, dagger: 22000}
seed_range: report
expert_row: true
recipes:
  - name: bcpilot_no_noise_rt   # no input noise, its DAgger flights on random-turn tracks
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
  - name: bcpilot_no_noise_rt_ar1_offset   # its policies with the candidate's sampling
    policy_of: bcpilot_no_noise_rt
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true}
