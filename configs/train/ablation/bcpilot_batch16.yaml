# ABLATION: the bcpilot recipe's training as it was until 2026-12-18 (configs/train/bcpilot.yaml
# with batch 16, the paper's). Every bcpilot figure measured before then is this recipe's;
# configs/study/batch_ablation.yaml's bcpilot row is it (docs/training.md, "Batch size").
# python -m training train DATA.npz --config configs/train/ablation/bcpilot_batch16.yaml --out MODEL.pt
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
batch_size: 16
split:
  mode: random               # 80/20, random as in the paper ("lap" holds out whole laps)
  train_fraction: 0.8
noise:
  enabled: true              # x~_k = x_k + (sigma_k / 20) eps at training time
  scale: 0.05
seed: 0
threads: 1
engine: fast                 # implementation choice: same maths as "autograd", faster
