# The bcpilot recipe's training (docs/training.md, "The bcpilot recipe"): the paper's recipe
# (configs/train/paper.yaml) with inputs clipped to the training range and an ensemble of 5
# networks averaged at inference (adopted 2026-12-16 on the fresh dev sets; the single network
# is configs/train/ablation/bcpilot_single.yaml), trained at batch 64 (adopted 2026-12-18 on
# dev seeds, configs/study/batch_ablation.yaml: 4x fewer optimiser steps, every task still
# completed; batch 16, the paper's, is configs/train/ablation/bcpilot_batch16.yaml).
# python -m training train DATA.npz --config configs/train/bcpilot.yaml --out MODEL.pt
model:
  hidden: [20, 20, 20, 20]   # 12 -> 20 -> 20 -> 20 -> 20 -> 3
  activation: tanh
  init: xavier_uniform       # Xavier initialisation, biases zero
  init_gain: 1.0
  # Open choices (the paper does not say; recorded in every checkpoint):
  output: clip               # inference output clipped to [-1, 1]; trained on the raw output
  standardize: true          # inputs standardised with the training split's mean/std
  clip_inputs: true          # a state beyond the demonstrations is read as the nearest demonstrated one
  members: 5                 # 5 independently initialised networks, averaged at inference
loss: mae                    # mean absolute error
optim:
  lr: 0.01                   # lr = 0.01 * 0.98^(epoch - 1)
  lr_decay: 0.98
  beta1: 0.9
  beta2: 0.999
  eps: 1.0e-8
  weight_decay: 0.0          # no regularisation
epochs: 100
batch_size: 64               # the paper: 16 (docs/training.md, "Batch size")
split:
  mode: random               # 80/20, random as in the paper ("lap" holds out whole laps)
  train_fraction: 0.8
noise:
  enabled: true              # x~_k = x_k + (sigma_k / 20) eps at training time
  scale: 0.05
seed: 0
threads: 1
engine: fast                 # implementation choice: same maths as "autograd", faster
