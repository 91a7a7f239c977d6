# Issue 18's warm-started DAgger rounds, 25 epochs each with the learning rate restarted at the
# config's 0.01 (warm_start_lr) instead of going on from the rounds before, on the study bench's dev
# sets (K = 2 x N = 2, dev seeds 10000+), where the continued schedule left the altitude band on task 3
# in both runs of set 1 at 25 and at 50 epochs (docs/training.md "Warm-started DAgger rounds").
# An exploratory row, not adopted.
# python -m training study --config configs/study/warm25_restart_k2n2_dev.yaml --run-dir runs/k2n2-warm25-restart
aircraft: f16
demo_task: task1
demo_flights: 2
demo_laps_per_flight: 3
sets: 2
runs_per_task: 2
eval_tasks:
  - {task: task1, laps: 9}
  - {task: task2, laps: 9}
  - {task: task3, waypoints: 10}
seeds:
  dev:    {demo: 10000, train: 10000, eval: 11000, dagger: 12000}
  report: {demo: 20000, train: 20000, eval: 21000, dagger: 22000}
seed_range: dev                # a benchmark is not a figure (bench_study.py passes --seeds dev too)
recipes:
  - name: bcpilot            # the project default (docs/training.md, "The bcpilot recipe"; an ensemble of 5 since 2026-12-16)
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6          # six 1-lap flights: the paper's six laps, six starts
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2, warm_start_epochs: 25, warm_start_lr: 0.01}   # rounds 1-2 warm-started, 25 epochs from lr 0.01
