# issue 18's study bench of the warm-started DAgger rounds (dagger.warm_start_epochs: 25, a recipe
# switch measured 2026-12-25 and not adopted: docs/training.md "Warm-started DAgger rounds"):
# bench_default_k2n2.yaml (0bcb101's default recipe at K = 2 x N = 2) with them, so that the bench
# prints what the switch buys against issue 18's main: python bench/bench_study.py --root BASELINE
#     --root . --config configs/study/bench_default_k2n2.yaml --config configs/study/bench_default_k2n2_warm.yaml --both-orders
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
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2, warm_start_epochs: 25}   # rounds 1-2 warm-started, 25 epochs
