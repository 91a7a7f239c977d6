# The ablation (python -m training study --config configs/study/ablation.yaml): one lever
# at a time from the paper row, on DEV seeds only (tuning is done here, never on the
# report seeds). K = 5 demonstration sets x N = 2 seeds per task (N = 4 in the study).
aircraft: f16
demo_task: task1
demo_flights: 2
demo_laps_per_flight: 3
sets: 5
runs_per_task: 2
eval_tasks:
  - {task: task1, laps: 9}
  - {task: task2, laps: 9}
  - {task: task3, waypoints: 10}
seeds:
  dev:    {demo: 10000, train: 10000, eval: 11000, dagger: 12000}
  report: {demo: 20000, train: 20000, eval: 21000, dagger: 22000}
seed_range: dev
recipes:
  - name: paper                 # the replication row
  - name: clip_inputs           # + inputs clipped to the training range (task 3's distance input)
    train_config: configs/train/ablation/clip_inputs.yaml
  - name: dart                  # + surface disturbances while demonstrating (recoveries)
    demo_bridge_config: configs/bridge/demonstrations.yaml
  - name: label_lag3            # + reaction-time compensation: label = stick 3 frames later
    preprocess_config: configs/train/ablation/preprocess_lag3.yaml
  - name: dagger                # + 2 DAgger rounds x 2 flights x 3 laps, expert as shadow
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 3}
  - name: bc_18laps             # BC with DAgger's labelled-data budget: 6 flights x 3 laps
    demo_flights: 6
  - name: shaped                # + stick shaping on the vehicle (F-16, aileron x0.5, elevator x0.25)
    aircraft: f16_shaped
  - name: wide_starts           # + six 1-lap flights starting off track/heading, up to 2.3 d out
    demo_bridge_config: configs/bridge/ablation/wide_starts.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
  - name: bcpilot               # the combination: wide starts + DART (6 x 1 lap) + clip_inputs
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    train_config: configs/train/ablation/bcpilot_single.yaml
  - name: bcpilot_dagger        # the combination + 2 DAgger rounds (flights as the demonstrations)
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    train_config: configs/train/ablation/bcpilot_single.yaml
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: ensemble              # + an ensemble of 5 networks averaged at inference (variance)
    train_config: configs/train/ablation/ensemble.yaml
  - name: bcpilot_ensemble      # bcpilot (no DAgger) with an ensemble of 5
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    train_config: configs/train/bcpilot.yaml
  - name: bcpilot_dagger_ensemble   # bcpilot_dagger with an ensemble of 5 in every training
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    train_config: configs/train/bcpilot.yaml
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
