# Issue 18's warm-started DAgger rounds on the REPORT seeds, side by side: the default recipe
# (bcpilot, rounds 1-2 warm-started for 25 epochs, adopted on dev seeds:
# configs/study/warm_dagger_ablation.yaml) and the same recipe with every round trained from
# scratch (the default until 2026-12-25), on the same demonstrations (the same round 0) and
# evaluation flights, with the expert on them. Nothing is tuned on these seeds: this is the
# adoption's check (>= 95 % of every task) and the likeness figures' price, measured.
# python -m training study --config configs/study/warm_dagger_report.yaml --run-dir runs/warm-report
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
recipes:
  - name: bcpilot            # the default (configs/study/default.yaml's row)
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2, warm_start_epochs: 25}
  - name: bcpilot_scratch    # every round 100 epochs from scratch (the default until 2026-12-25)
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
