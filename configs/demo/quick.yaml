# The same pipeline with small counts (python -m training demo --quick, `make quick`): about ten
# minutes on two cores. Its study stage (configs/study/quick.yaml) flies the default recipe,
# bcpilot, and the expert on the same flights; REPORT.md leads with them.
aircraft: f16
demo_task: task1
demo_flights: 2
demo_laps_per_flight: 1
demo_seed: 0
preprocess_config: configs/train/preprocess.yaml
train_config: configs/train/paper.yaml
epochs: 10
eval_tasks:
  - {task: task1, laps: 1}
  - {task: task2, laps: 1}
  - {task: task3, waypoints: 3}
eval_runs: 2
eval_seed: 1000
transfer:
  enabled: true
  aircraft: [f15, f16_heavy_sluggish]   # each target in 05_transfer/NAME/
  demo_flights: 2
  demo_laps_per_flight: 1
  epochs: [2, 5]
  runs: 1
  max_waypoints: 3
  seed: 2000
  demo_seed: 500
  finetune: {replay_fraction: 0.3}   # full.yaml's A at small counts
  dagger: {rounds: 1, flights_per_round: 1, laps_per_flight: 1}
  select_against_zero_shot: true
  select_flights: 1
  final_tasks:                       # the kept policy on the target's tasks 1-3 (issue 20)
    - {task: task1, laps: 1}
    - {task: task2, laps: 1}
    - {task: task3, waypoints: 3}
  final_runs: 1
study_config: configs/study/quick.yaml   # the study's smoke version
