# ABLATION (issue 19, the altitude the clone does not hold; docs/likeness.md): the bcpilot
# recipe's training (configs/train/bcpilot.yaml: an ensemble of 5 at batch 64) without the
# training-time input noise. The paper's noise is sigma_k / 20 of each input's spread over the
# data; for wp_i_z that is about 0.0125, the body-frame size of a 190 m altitude error 15 km
# out, so the noise drowns the signal of being high or low and the fitted elevator answers
# it at a fraction of the labels' size (docs/training.md, "Diagnosis: the elevator").
# python -m training train DATA.npz --config configs/train/ablation/bcpilot_b64_no_noise.yaml --out MODEL.pt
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
  enabled: false             # ABLATION: no input noise (the paper: x~_k = x_k + (sigma_k / 20) eps)
  scale: 0.05
seed: 0
threads: 1
engine: fast                 # implementation choice: same maths as "autograd", faster
