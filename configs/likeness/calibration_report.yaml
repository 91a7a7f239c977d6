# The likeness figures on known pilots, on the REPORT flights of configs/study/likeness_report.yaml
# and likeness_mixed_tracks_report.yaml (tasks 1-3 at full length, 4 evaluation seeds: the
# flights whose clone figures docs/likeness.md reports), then each variant below on the same
# flights at seed + seed_offset. The scale the report-seed AUC and d-bar tau* ratio are read
# against (docs/likeness.md, "The figures on known pilots"); nothing is tuned on it.
# python -m training likeness-calibrate --config configs/likeness/calibration_report.yaml --run-dir runs/likeness-calibration-report
study_config: configs/study/likeness_mixed_tracks_report.yaml
seed_offset: 500
variants:
  - name: same_pilot
    note: nothing (other seeds only)
  - name: tremor_x0.9
    note: tremor x 0.9
    human: {tremor: [0.054, 0.027, 0.0045]}
  - name: tremor_x0.95
    note: tremor x 0.95
    human: {tremor: [0.057, 0.0285, 0.00475]}
  - name: tremor_x1.05
    note: tremor x 1.05
    human: {tremor: [0.063, 0.0315, 0.00525]}
  - name: tremor_x1.1
    note: tremor x 1.1
    human: {tremor: [0.066, 0.033, 0.0055]}
  - name: delay_plus_0.05s
    note: reaction delay 0.25-0.35 s (from 0.2-0.3)
    human: {reaction_delay_s: [0.25, 0.35]}
  - name: roll_damp_x0.8
    note: roll damping gain x 0.8 (0.256 from 0.32)
    practice: {k_roll_damp: 0.256}
  - name: lead_x1.2
    note: turn lead x 1.2 (336 m from 280 m)
    practice: {turn_lead_m: 336.0}
