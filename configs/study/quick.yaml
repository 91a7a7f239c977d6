# Smoke version of the study (python -m training study --quick; CI runs it): K = 2 sets of
# two 1-lap demonstrations, 10 epochs, one seed per short task. Dev seeds: nothing here is
# a figure.
aircraft: f16
demo_task: task1
demo_flights: 2
demo_laps_per_flight: 1
sets: 2
runs_per_task: 1
eval_tasks:
  - {task: task1, laps: 1}
  - {task: task2, laps: 1}
  - {task: task3, waypoints: 3}
seed_range: dev
recipes:
  - name: paper
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/paper.yaml
    epochs: 10
