# Issue 19, section 2: the sampling lever against the default recipe on DEV seeds, at the
# quick study's counts (configs/study/quick.yaml). The sampling rows fly bcpilot's own
# trained checkpoints (`policy_of: bcpilot`: one training per set, not four), each with a
# noise model attached to its policy file by its export (the recipe's `sampling:` setting:
# `training export --stick-noise`, docs/likeness.md):
#   bcpilot          the default: the ensemble's mean
#   bcpilot_ar1_half AR(1) stick noise fitted to the policy's residuals on its
#                    demonstrations, sigma x 0.5
#   bcpilot_ar1      the same noise at its fitted size
#   bcpilot_ar1_offset  bcpilot_ar1 with the policy's mean residual added to its output
aircraft: f16
demo_task: task1
demo_flights: 2
demo_laps_per_flight: 1
sets: 2
runs_per_task: 2
eval_tasks:
  - {task: task1, waypoints: 3}
  - {task: task2, waypoints: 3}
  - {task: task3, waypoints: 3}
seed_range: dev
recipes:
  - name: bcpilot
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 2
    demo_laps_per_flight: 1
    epochs: 30
    dagger: {rounds: 1, flights_per_round: 1, laps_per_flight: 1}
  - name: bcpilot_ar1_half
    policy_of: bcpilot
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 2
    demo_laps_per_flight: 1
    epochs: 30
    dagger: {rounds: 1, flights_per_round: 1, laps_per_flight: 1}
    sampling: {noise_scale: 0.5}
  - name: bcpilot_ar1
    policy_of: bcpilot
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 2
    demo_laps_per_flight: 1
    epochs: 30
    dagger: {rounds: 1, flights_per_round: 1, laps_per_flight: 1}
    sampling: {noise_scale: 1.0}
  - name: bcpilot_ar1_offset   # bcpilot_ar1 + the policy's mean residual added (--noise-offset)
    policy_of: bcpilot
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 2
    demo_laps_per_flight: 1
    epochs: 30
    dagger: {rounds: 1, flights_per_round: 1, laps_per_flight: 1}
    sampling: {noise_scale: 1.0, offset: true}
