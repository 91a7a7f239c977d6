# Issue 19, section 2, on DEV seeds: the expert's own hand on the 0.25 s network (docs/likeness.md,
# "The expert's hand on the 0.25 s network"). The nineteenth session's hand (0.1 s on the 0.2 s
# network) calmed the stick's texture on every task; on the 0.25 s network tasks 2-3 have the
# pilot's texture and task 1 is rougher than the pilot's (0.120-0.125 against 0.110). This row
# passes that network's answer through the expert's own hand rule at its own lag (0.05 s,
# companion/pilots/expert.py HumanConfig.hand_lag_s), then the noise sized by the state, beside the
# same rows without it, kept from likeness_delay025i_rt2_dev.yaml in the same run folder; the
# dev sets, seeds, DAgger seeds and evaluation flights of that config; the report seeds untouched.
# python -m training study --config configs/study/likeness_delay025i_hand_dev.yaml --run-dir runs/delay025i-rt2-dev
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
  - name: bcpilot_no_noise_rt1_delay025i_hand005_ar1s_offset   # the expert's own 0.05 s hand lag, then the state-sized noise
    policy_of: bcpilot_no_noise_rt1_delay025i
    preprocess_config: configs/train/ablation/preprocess_delay025i.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 3, laps_per_flight: 2, track_flights: 1,
             track: configs/tracks/train_random_turns.yaml, waypoints_per_flight: 10}
    sampling: {noise_scale: 1.0, offset: true, noise_state: true, hand_lag_s: 0.05}
