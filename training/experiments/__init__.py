"""Experiments on top of the training pipeline: flights and what they measure.

rollout      one bridge + companion flight (real processes, lockstep)
evaluate     many seeded flights of a policy, scored (eq. 12-13)
study        reliability over independent demonstration sets and seeds
transfer     the second-FDM study (paper section VI)
fdm_compare  step responses of two aircraft configs
demo         the whole paper in one run folder
report       REPORT.md and its figures (plots)
"""
