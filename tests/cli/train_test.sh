#!/usr/bin/env bash
# The training commands end to end on a tiny PushT set: train-wm twice at one thread gives the same weights,
# recalibrate-wm's "before" validation reproduces the trainer's logged validation of the exported checkpoint
# (so the import is exact), and train-prior trains on the result.
set -euo pipefail
export PYTHONPATH="$(cd "$(dirname "$0")" && pwd)${PYTHONPATH:+:$PYTHONPATH}"  # safetensors_raw.py
prism="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$prism collect --task pusht --episodes 12 --seed 3 --image-size 16 --out "$tmp/train.h5" --quiet --json > /dev/null
for run in a b; do
  $prism train-wm --task pusht --data "$tmp/train.h5" --out "$tmp/$run/wm.safetensors" --config '{"encoder_channels":[8,16]}' \
    --epochs 2 --steps-per-epoch 3 --batch 4 --warmup 2 --threads 1 --quiet --json > "$tmp/$run.json"
done
$prism recalibrate-wm --wm "$tmp/a/wm.safetensors" --data "$tmp/train.h5" --out "$tmp/rec.safetensors" --batches 3 --batch 4 \
  --json > "$tmp/rec.json"
$prism train-prior --task pusht --data "$tmp/train.h5" --wm "$tmp/rec.safetensors" --out "$tmp/prior.safetensors" --epochs 1 \
  --threads 1 --quiet --json > "$tmp/prior.json"
$prism train-prior --task pusht --data "$tmp/train.h5" --wm "$tmp/rec.safetensors" --out "$tmp/prior-h/prior.safetensors" \
  --epochs 1 --goal-offset-max 3 --threads 1 --quiet --json > "$tmp/prior-h.json"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
from safetensors_raw import header, tensors
a, meta_a = tensors(f"{tmp}/a/wm.safetensors"), header(f"{tmp}/a/wm.safetensors")[1]
b = tensors(f"{tmp}/b/wm.safetensors")
assert a.keys() == b.keys() and all(a[k] == b[k] for k in a), "train-wm is not deterministic at one thread"
run = json.load(open(f"{tmp}/a.json"))
best = [e for e in run["epochs"] if e["epoch"] == run["best_epoch"]][0]
rec = json.load(open(f"{tmp}/rec.json"))
for k in ["val_pred", "val_rollout", "val_sigreg"]:
    assert abs(rec["before"][k] - best[k]) <= 1e-6 * max(1.0, abs(best[k])), (k, rec["before"][k], best[k])
r, meta_r = tensors(f"{tmp}/rec.safetensors"), header(f"{tmp}/rec.safetensors")[1]
assert json.loads(meta_r["provenance"])["bn_recalibration"]["batches"] == 3
assert meta_r["config"] == meta_a["config"] and meta_r["scaler"] == meta_a["scaler"]
changed = [k for k in a if a[k] != r[k]]
assert changed and all("running_" in k for k in changed), changed  # only BatchNorm statistics move
prior = json.load(open(f"{tmp}/prior.json"))
assert prior["best_epoch"] == 1, prior
assert prior["goal_offset_max"] == 0
hind = json.load(open(f"{tmp}/prior-h.json"))  # hindsight goals: same samples, other goals, so another loss
assert hind["goal_offset_max"] == 3 and hind["train_samples"] == prior["train_samples"], hind
assert hind["best_val_nll"] != prior["best_val_nll"], (hind, prior)
assert json.loads(header(f"{tmp}/prior-h/prior.safetensors")[1]["provenance"])["goal"] == "o ~ U[1, 3] ahead"
PY
echo ok
