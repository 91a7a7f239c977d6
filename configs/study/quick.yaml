# Smoke version of the study (python -m training study --quick; the study stage of
# `make quick`): the project's default recipe, bcpilot (configs/study/default.yaml), at small
# counts so that `make quick` stays near ten minutes on two cores: K = 2 sets of two 1-lap
# demonstrations, one DAgger round of one 1-lap flight, 30 epochs (the full recipe: six
# demonstrations, two rounds of two 2-lap flights, 100 epochs), N = 2 seeds (two, so the
# expert's run-to-run d-bar tau* exists) of the first three waypoints of each task (a 1-lap
# flight of task 1 is 5 minutes of flight, about 50 s of a loaded core). The expert flies
# the same evaluation flights (the "flies like its pilot" section). The paper's recipe is
# the demo's own single-set stages. Dev seeds: nothing here is a figure. A second row,
# bcpilot_ar1_offset, flies bcpilot's own policies with issue 19's sampling lever (its
# export only: `policy_of`), so the likeness section compares the two.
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
  - name: bcpilot_ar1_offset  # issue 19's sampling lever: bcpilot's own policies (policy_of), AR(1) stick noise + mean residual
    policy_of: bcpilot
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 2
    demo_laps_per_flight: 1
    epochs: 30
    dagger: {rounds: 1, flights_per_round: 1, laps_per_flight: 1}
    sampling: {noise_scale: 1.0, offset: true}
