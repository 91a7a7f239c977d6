#!/bin/bash
# Issue 20, the dynamics-randomisation lever on dev seeds (docs/training.md, "Transfer
# levers"): the transfer ablation's base recipe with its demonstrations and DAgger flights
# on configs/aircraft/f16_randomised.yaml instead of the F-16, then the ablation's zero-shot
# and DAgger + replay rows on the F-15 and the heavy F-16.
#   A=runs/transfer-ablation-dev  (the ablation's F-15 and heavy-F-16 demonstrations:
#     $A/f15_demos/flights and $A/heavy/demos/flights, six 1-lap expert flights each on seeds
#     15000-15005: python -m training eval expert --task task1 --laps 1 --runs 6 --seed 15000
#     --aircraft f15 --bridge-config configs/bridge/bcpilot_demonstrations.yaml --out ...)
#   R=runs/transfer-rand-dev      (this run's folder)
# An evaluation whose runs fail exits 1; the script goes on (the heavy F-16's zero-shot does).
set -uo pipefail
R=${R:-runs/transfer-rand-dev}
A=${A:-runs/transfer-ablation-dev}
PY=${PY:-python}
ts() { echo "[$(date +%T)] $*"; }
ts demos
$PY -m training eval expert --task task1 --laps 1 --runs 6 --seed 10000 --aircraft f16_randomised \
  --bridge-config configs/bridge/bcpilot_demonstrations.yaml --out $R/f16r_demos
ts base dagger
$PY -m training dagger $R/f16r_demos/flights/task1_0?.tlog --out-dir $R/f16r_dagger --rounds 2 \
  --flights 2 --laps 2 --task task1 --aircraft f16_randomised --config configs/train/bcpilot.yaml \
  --preprocess-config configs/train/preprocess.yaml --seed 10000 --flight-seed 12000 \
  --bridge-config configs/bridge/bcpilot_demonstrations.yaml || exit 1
for ac in f16 f15 f16_heavy_sluggish; do
  ts zero-shot $ac
  $PY -m training eval $R/f16r_dagger/policy.pt --task task1 --waypoints 15 --runs 3 --seed 16000 \
    --aircraft $ac --out $R/eval/zero_shot_$ac
done
for ac in f15 f16_heavy_sluggish; do
  demos=$A/f15_demos/flights; [ $ac = f15 ] || demos=$A/heavy/demos/flights
  ts dagger+replay $ac
  $PY -m training dagger $demos/task1_0?.tlog --out-dir $R/dagger_replay_$ac --rounds 2 --flights 2 \
    --laps 2 --task task1 --aircraft $ac --config configs/train/bcpilot.yaml \
    --preprocess-config configs/train/preprocess.yaml --flight-seed 17000 \
    --base $R/f16r_dagger/policy.pt --finetune-args '--replay base --replay-fraction 0.3'
  $PY -m training eval $R/dagger_replay_$ac/policy.pt --task task1 --waypoints 15 --runs 3 \
    --seed 16000 --aircraft $ac --out $R/eval/dagger_replay_$ac
done
ts reference: the un-randomised base on the F-16
$PY -m training eval $A/f16_dagger/policy.pt --task task1 --waypoints 15 --runs 3 --seed 16000 \
  --aircraft f16 --out $R/eval/unrandomised_base_f16
ts done
