# Where the expert's stick texture comes from, and its direction gap (docs/likeness.md, "Where
# the pilot's texture comes from"): the expert on the DEV flights of the issue-19 dev studies
# (tasks 1-3 at full length, 4 evaluation seeds), then the expert with each of its two sources of
# variability taken out, alone or both, on the same flights at seed + seed_offset: the tremor
# (zero-mean stick noise) and the reaction delay drawn afresh for every decision (0.2 or 0.3 s
# at 10 Hz). Scored as a study scores a clone; a diagnosis, nothing is tuned on it.
# python -m training likeness-calibrate --config configs/likeness/texture_sources_dev.yaml --run-dir runs/texture-sources-dev
study_config: configs/study/likeness_mixed_tracks_dev.yaml
seed_offset: 500
variants:
  - name: same_pilot
    note: nothing (other seeds only)
  - name: no_tremor
    note: no tremor (the delay still drawn every decision)
    human: {tremor: [0.0, 0.0, 0.0]}
  - name: delay_0.2s
    note: the reaction delay fixed at 0.2 s (the tremor kept)
    human: {reaction_delay_s: [0.2, 0.2]}
  - name: delay_0.3s
    note: the reaction delay fixed at 0.3 s (the tremor kept)
    human: {reaction_delay_s: [0.3, 0.3]}
  - name: delay_0.2s_no_tremor
    note: neither (the delay fixed at 0.2 s, no tremor)
    human: {reaction_delay_s: [0.2, 0.2], tremor: [0.0, 0.0, 0.0]}
  - name: delay_0.2s_roll_damp_0.235
    note: the delay fixed at 0.2 s and the roll damping gain the 0.2 s clone learnt (0.235 from 0.32)
    human: {reaction_delay_s: [0.2, 0.2]}
    practice: {k_roll_damp: 0.235}
  - name: roll_damp_0.235
    note: the roll damping gain the 0.2 s clone learnt (0.235 from 0.32)
    practice: {k_roll_damp: 0.235}
