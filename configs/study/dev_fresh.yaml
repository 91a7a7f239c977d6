# Fresh DEV demonstration sets for tuning (python -m training study --config
# configs/study/dev_fresh.yaml): the default recipe on five dev sets that no earlier
# ablation used (expert seeds 10500+, training 10500+, evaluation 11100+, DAgger 30000+),
# N = 4 seeds per task. The report seeds are untouched. Tasks 2 and 3 only: on the report
# seeds task 1 completed 20/20, and the unseen tracks are where the recipe still fails.
aircraft: f16
demo_task: task1
demo_flights: 6
demo_laps_per_flight: 1
sets: 5
runs_per_task: 4
eval_tasks:
  - {task: task2, laps: 9}
  - {task: task3, waypoints: 10}
seeds:
  dev:    {demo: 10500, train: 10500, eval: 11100, dagger: 30000}
  report: {demo: 20000, train: 20000, eval: 21000, dagger: 22000}
seed_range: dev
recipes:
  - name: bcpilot_dagger     # the project default until 2026-12-16: one network
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_single.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_dagger_ensemble   # with an ensemble of 5 in every training: the project default since
                                    # 2026-12-16, exactly as configs/study/default.yaml's bcpilot row
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/bcpilot.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2}
  - name: bcpilot_dagger_select     # bcpilot_dagger (one network) with closed-loop selection of the last round's
    preprocess_config: configs/train/preprocess.yaml
    train_config: configs/train/ablation/bcpilot_single.yaml
    demo_bridge_config: configs/bridge/bcpilot_demonstrations.yaml
    demo_flights: 6
    demo_laps_per_flight: 1
    dagger: {rounds: 2, flights_per_round: 2, laps_per_flight: 2, select_candidates: 3, select_flights: 2}
