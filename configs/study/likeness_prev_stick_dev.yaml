# Issue 19, section 2, on DEV seeds: the previous stick as an input (lever "state that carries
# the pilot's dynamics"; a departure from the paper's 12-D state, docs/likeness.md). The
# candidate recipe (trained without the input noise; configs/study/likeness_texture_dev.yaml)
# with the stick flown at each frame appended to its state (15 inputs;
# configs/train/preprocess_previous_stick.yaml, for the demonstrations and every DAgger
# round), flown deterministic and with the candidate's sampling (AR(1) stick noise fitted to
# its residuals, plus their mean), beside the expert flying the same flights. The dev sets of
# configs/study/likeness_fit_dev.yaml (the same demonstrations and evaluation flights, so its
# rows compare with those of likeness_texture_dev); the report seeds are untouched.
# python -m training study --config configs/study/likeness_prev_stick_dev.yaml --run-dir runs/prev-stick-dev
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
  - name: bcpilot_no_noise_prev   # no input noise, the previous stick as input
    preprocess_config: configs/train/preprocess_previous_stick.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_no_noise_prev_ar1_offset   # its own policies with the sampling lever
    policy_of: bcpilot_no_noise_prev
    preprocess_config: configs/train/preprocess_previous_stick.yaml
    train_config: configs/train/ablation/bcpilot_b64_no_noise.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
    sampling: {noise_scale: 1.0, offset: true}
