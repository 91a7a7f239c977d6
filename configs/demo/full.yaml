# The full reproduction (python -m training demo / make demo). Counts follow the paper
# (SPEC.md sections 3-7); the evaluation seeds are never used for demonstrations.
aircraft: f16
demo_task: task1
demo_flights: 2              # run in parallel ...
demo_laps_per_flight: 3      # ... 6 laps of task 1 in all, as in the paper
demo_seed: 0
preprocess_config: configs/train/preprocess.yaml
train_config: configs/train/paper.yaml
eval_tasks:
  - {task: task1, laps: 9}
  - {task: task2, laps: 9}
  - {task: task3, waypoints: 10}   # one pass of the zig-zag
eval_runs: 5
study_config: configs/study/default.yaml   # the headline: K = 5 sets x N = 4 seeds, report seeds
ablation_studies: [runs/ablation-dev, runs/ablation-dev2, runs/ablation-dev-n4]   # dev-seed ablation tables shown in REPORT.md when present
baselines: runs/baselines/baselines.json   # the imitation library beside bcpilot (docs/training.md), shown when present
eval_seed: 1000
transfer:
  enabled: true
  aircraft: [f15, f16_heavy_sluggish]   # two targets (issue 20), each in 05_transfer/NAME/
  demo_flights: 2
  demo_laps_per_flight: 3
  epochs: [5, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100]
  runs: 5                    # seeded runs per checkpoint (the paper: 3)
  max_waypoints: 15
  seed: 2000
  demo_seed: 500
  base_recipe: bcpilot       # A fine-tunes the study's bcpilot set-0 policy; A and B use its configs
  # Policy A is the retraining recipe adopted on dev seeds (docs/training.md, "Transfer levers"):
  # DAgger on the target from the base (its expert the shadow), every round's fine-tune
  # replaying 30 % F-16 rows, then kept only if it flies better than the untouched base.
  # Remove these three keys for the paper's plain fine-tune.
  finetune: {replay_fraction: 0.3}
  dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  select_against_zero_shot: true
  final_tasks:               # the kept policy on the target's tasks 1-3, as the F-16 is evaluated (issue 20)
    - {task: task1, laps: 9}
    - {task: task2, laps: 9}
    - {task: task3, waypoints: 10}
  final_runs: 5
  final_seed: 2600
