#!/usr/bin/env bash
# The two-stage world-model pipeline end to end on a tiny PushT set:
#   * train-wm with --max-frames-in-memory (chunked epochs) trains, and a run stopped after
#     epoch 1 and continued with --resume gives the same weights as an uninterrupted one; a warm
#     restart (--init-from) starts from a trained file's weights and resumes the same way; a
#     --max-minutes stop inside an epoch drops that epoch (export, curves and checkpoint end at the
#     last whole one, and the resume is still the uninterrupted run), one at its last step keeps it;
#     --keep-every exports each Nth epoch beside the best file;
#   * train-predictor (stage 2 on cached latents) is bit-reproducible at one thread, reuses its
#     latent cache, resumes bit-identically, leaves the encoder's tensors untouched, and a file it
#     writes loads in the Eigen engine (prism eval runs with it); --predictor-hidden trains a fresh,
#     seeded predictor of another width behind the same frozen encoder; --data-repeat weights a set
#     (all ones = the unweighted run) and bad values are refused by name;
#   * planner-data records the planner's executed steps as a dataset whose episode count, lengths
#     and success agree with prism eval on the same pairs and seed.
set -euo pipefail
export PYTHONPATH="$(cd "$(dirname "$0")" && pwd)${PYTHONPATH:+:$PYTHONPATH}"  # safetensors_raw.py
prism="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cfg='{"encoder_channels":[8,16]}'
$prism collect --task pusht --episodes 16 --seed 3 --image-size 16 --pace 0.6 --detour-probability 0.5 --noise 0.1 --noise-max 0.4 \
  --out "$tmp/train.h5" --quiet --json > "$tmp/collect.json"
base=(--task pusht --data "$tmp/train.h5" --epochs 2 --steps-per-epoch 3 --batch 4 --warmup 2 --threads 1
       --max-frames-in-memory 600 --quiet --json)
common=("${base[@]}" --config "$cfg")
$prism train-wm "${common[@]}" --out "$tmp/full/wm.safetensors" --keep-every 1 > "$tmp/full.json"
# Stopped after its first epoch (checkpointed), then resumed.
$prism train-wm "${common[@]}" --out "$tmp/kill/wm.safetensors" --stop-after-epochs 1 > "$tmp/stopped.json"
$prism train-wm "${common[@]}" --out "$tmp/kill/wm.safetensors" --resume > "$tmp/resumed.json"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
j = json.load(open(tmp + "/full.json"))
assert j["chunked"] is True, j
assert all(e["train_windows_this_epoch"] < j["train_windows"] for e in j["epochs"]), "chunked epochs should see a subset"
st = json.load(open(tmp + "/stopped.json"))
assert st["stopped_early"] is True and len(st["epochs"]) == 1, st
assert json.load(open(tmp + "/resumed.json"))["resumed_after_epoch"] == 1
# --keep-every 1: every whole epoch exported beside the best file, named and labelled by its epoch; the best file is
# the snapshot of the best epoch.
from safetensors_raw import header, tensors
assert j["snapshots"] == [f"{tmp}/full/wm.epoch{n}.safetensors" for n in (1, 2)], j["snapshots"]
for n in (1, 2):
    assert json.loads(header(f"{tmp}/full/wm.epoch{n}.safetensors")[1]["provenance"])["epoch"] == n
best = json.loads(header(f"{tmp}/full/wm.safetensors")[1]["provenance"])["epoch"]
assert best == j["best_epoch"], (best, j["best_epoch"])
assert tensors(f"{tmp}/full/wm.safetensors") == tensors(f"{tmp}/full/wm.epoch{best}.safetensors")
assert json.load(open(tmp + "/stopped.json"))["snapshots"] == [], "no --keep-every, no snapshots"
PY
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
from safetensors_raw import header, tensors
a, b = tensors(f"{tmp}/full/wm.safetensors"), tensors(f"{tmp}/kill/wm.safetensors")
r = json.load(open(f"{tmp}/resumed.json"))
full = json.load(open(f"{tmp}/full.json"))
assert [e["val_pred"] for e in r["epochs"]] == [e["val_pred"] for e in full["epochs"]], (r["epochs"], full["epochs"])
assert a.keys() == b.keys() and all(a[k] == b[k] for k in a), "a resumed train-wm differs from an uninterrupted one"
PY

# A --max-minutes stop inside an epoch drops that epoch: the exported file, the curves and the checkpoint all end at the
# last whole epoch, and a resume from there is still the uninterrupted run. A stop at an epoch's last step keeps it.
$prism train-wm "${common[@]}" --out "$tmp/kill1/wm.safetensors" --stop-after-epochs 1 > /dev/null
rm -rf "$tmp/cut" && cp -r "$tmp/kill1" "$tmp/cut"
$prism train-wm "${common[@]}" --out "$tmp/cut/wm.safetensors" --resume --max-minutes 1e-9 > "$tmp/cut.json"
one=(--task pusht --data "$tmp/train.h5" --epochs 2 --steps-per-epoch 1 --batch 4 --warmup 2 --threads 1
     --max-frames-in-memory 600 --quiet --json --config "$cfg")
$prism train-wm "${one[@]}" --out "$tmp/last/wm.safetensors" --max-minutes 1e-9 > "$tmp/last.json"
python3 - "$tmp" <<'PY2'
import json, sys
tmp = sys.argv[1]
from safetensors_raw import header
cut = json.load(open(f"{tmp}/cut.json"))
assert cut["stopped_by_time_limit"] is True and cut["discarded_partial_epoch_steps"] == 1, cut
assert [e["epoch"] for e in cut["epochs"]] == [1], cut["epochs"]
st = json.load(open(f"{tmp}/cut/wm.ckpt/state.json"))
assert st["epoch"] == 1, st["epoch"]
prov = json.loads(header(f"{tmp}/cut/wm.safetensors")[1]["provenance"])
assert prov["epoch"] == st["best_epoch"] == 1, (prov["epoch"], st["best_epoch"])
assert len(open(f"{tmp}/cut/wm.csv").read().splitlines()) == 2, "the dropped epoch has a csv row"
PY2
$prism train-wm "${common[@]}" --out "$tmp/cut/wm.safetensors" --resume > /dev/null
# The loss options are part of the run's identity: a resume with another SIGReg weight is refused; a checkpoint written
# before they were (its run key without them) still resumes, to the uninterrupted run.
rm -rf "$tmp/lam" && cp -r "$tmp/kill1" "$tmp/lam"
if $prism train-wm "${common[@]}" --sigreg-lambda 0.5 --out "$tmp/lam/wm.safetensors" --resume > /dev/null 2> "$tmp/err"; then
  echo "a resume with another --sigreg-lambda accepted"; exit 1
fi
grep -q "other options" "$tmp/err"
rm -rf "$tmp/old" && cp -r "$tmp/kill1" "$tmp/old"
python3 - "$tmp/old/wm.ckpt/state.json" <<'PY2'
import json, sys
st = json.load(open(sys.argv[1]))
assert st["run"]["sigreg_lambda"] == 0.09, st["run"]
for k in ("sigreg_lambda", "rollout_weight", "weight_decay", "warmup_steps", "grad_clip", "sigreg_directions",
          "select_by_total", "val_fraction", "val_windows"):
    del st["run"][k]
json.dump(st, open(sys.argv[1], "w"))
PY2
$prism train-wm "${common[@]}" --out "$tmp/old/wm.safetensors" --resume > /dev/null
python3 - "$tmp" <<'PY2'
import json, sys
tmp = sys.argv[1]
from safetensors_raw import tensors
a, b = tensors(f"{tmp}/full/wm.safetensors"), tensors(f"{tmp}/cut/wm.safetensors")
assert a.keys() == b.keys() and all(a[k] == b[k] for k in a), "a resume after a mid-epoch stop differs from an uninterrupted run"
c = tensors(f"{tmp}/old/wm.safetensors")
assert a.keys() == c.keys() and all(a[k] == c[k] for k in a), "a resume from a checkpoint without loss options differs"
last = json.load(open(f"{tmp}/last.json"))
assert last["stopped_by_time_limit"] is True and last["discarded_partial_epoch_steps"] == 0, last
assert [e["epoch"] for e in last["epochs"]] == [1] and last["epochs"][0]["step"] == 1, last["epochs"]
st = json.load(open(f"{tmp}/last/wm.ckpt/state.json"))
assert st["epoch"] == 1 and st["step"] == 1, "a stop at an epoch's last step should checkpoint the epoch"
PY2

# A warm restart (--init-from): starts from the trained weights (its starting validation is the file's, i.e. its
# best epoch's), resumes bit-identically, and refuses another config, another seed (split) and a resume that drops
# --init-from.
$prism train-wm "${common[@]}" --init-from "$tmp/full/wm.safetensors" --out "$tmp/warm/wm.safetensors" > "$tmp/warm.json"
$prism train-wm "${common[@]}" --init-from "$tmp/full/wm.safetensors" --out "$tmp/warm2/wm.safetensors" --stop-after-epochs 1 > /dev/null
$prism train-wm "${common[@]}" --init-from "$tmp/full/wm.safetensors" --out "$tmp/warm2/wm.safetensors" --resume > "$tmp/warm2.json"
if $prism train-wm "${base[@]}" --config '{"encoder_channels":[8,8]}' --init-from "$tmp/full/wm.safetensors" \
     --out "$tmp/bad/wm.safetensors" > /dev/null 2> "$tmp/err"; then
  echo "--init-from with another config accepted"; exit 1
fi
grep -q "has config" "$tmp/err"
if $prism train-wm "${common[@]}" --seed 9 --init-from "$tmp/full/wm.safetensors" --out "$tmp/bad2/wm.safetensors" \
     > /dev/null 2> "$tmp/err"; then
  echo "--init-from with another seed accepted"; exit 1
fi
grep -q "episode split" "$tmp/err"
if $prism train-wm "${common[@]}" --out "$tmp/warm2/wm.safetensors" --resume > /dev/null 2> "$tmp/err"; then
  echo "a resume without the run's --init-from accepted"; exit 1
fi
grep -q "other options" "$tmp/err"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
from safetensors_raw import header, tensors
full, warm, warm2 = (json.load(open(f"{tmp}/{n}.json")) for n in ("full", "warm", "warm2"))
best = full["epochs"][full["best_epoch"] - 1]
assert abs(warm["init_val"]["val_pred"] - best["val_pred"]) < 1e-6, (warm["init_val"], best)
assert warm["init_from"].endswith("full/wm.safetensors") and warm2["init_val"] == warm["init_val"], (warm, warm2)
a, b = tensors(f"{tmp}/warm/wm.safetensors"), tensors(f"{tmp}/warm2/wm.safetensors")
assert a.keys() == b.keys() and all(a[k] == b[k] for k in a), "a resumed warm restart differs from an uninterrupted one"
prov = json.loads(header(f"{tmp}/warm/wm.safetensors")[1]["provenance"])
assert prov["init_from"]["file"].endswith("full/wm.safetensors") and prov["init_from"]["provenance"]["epoch"] == full["best_epoch"], prov
PY

# Stage 2.
s2=(--encoder "$tmp/full/wm.safetensors" --data "$tmp/train.h5" --windows 64 --batch 8 --eval-every 4 --threads 1
    --val-windows 32 --quiet --json)
$prism train-predictor "${s2[@]}" --out "$tmp/s2a/wm.safetensors" > "$tmp/s2a.json"
$prism train-predictor "${s2[@]}" --out "$tmp/s2b/wm.safetensors" --cache-dir "$tmp/s2a/latents" > "$tmp/s2b.json"
# Stopped after its first checkpoint, then resumed.
$prism train-predictor "${s2[@]}" --out "$tmp/s2c/wm.safetensors" --windows 6400 --stop-after-steps 4 > "$tmp/s2c-stop.json"
$prism train-predictor "${s2[@]}" --out "$tmp/s2c/wm.safetensors" --windows 6400 --resume > "$tmp/s2c.json"
$prism train-predictor "${s2[@]}" --out "$tmp/s2d/wm.safetensors" --windows 6400 --cache-dir "$tmp/s2a/latents" > "$tmp/s2d.json"
if $prism train-predictor "${s2[@]}" --out "$tmp/s2c/wm.safetensors" --windows 128 --resume > /dev/null 2> "$tmp/err"; then
  echo "resume with other options accepted"; exit 1
fi
grep -q "other options" "$tmp/err"
if $prism train-predictor "${s2[@]}" --out "$tmp/s2c/wm.safetensors" --windows 6400 --lr 5e-4 --resume > /dev/null 2> "$tmp/err"; then
  echo "resume with another --lr accepted"; exit 1
fi
grep -q "other options" "$tmp/err"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
from safetensors_raw import header, tensors
a, meta = tensors(f"{tmp}/s2a/wm.safetensors"), header(f"{tmp}/s2a/wm.safetensors")[1]
b = tensors(f"{tmp}/s2b/wm.safetensors")
assert all(a[k] == b[k] for k in a), "train-predictor is not deterministic at one thread"
ja, jb = json.load(open(f"{tmp}/s2a.json")), json.load(open(f"{tmp}/s2b.json"))
assert ja["sources"][0]["latents"]["reused"] is False and jb["sources"][0]["latents"]["reused"] is True
enc = tensors(f"{tmp}/full/wm.safetensors")
frozen = [k for k in enc if k.startswith(("encoder.", "projector."))]
assert frozen and all(a[k] == enc[k] for k in frozen), "stage 2 changed the frozen encoder"
assert any(a[k] != enc[k] for k in a if k.startswith("predictor.")), "stage 2 did not train the predictor"
prov = json.loads(meta["provenance"])
assert prov["stage"] == 2 and prov["windows_seen"] <= 64 and prov["select_rule"].startswith("lowest val_pred")
c = tensors(f"{tmp}/s2c/wm.safetensors")
d = tensors(f"{tmp}/s2d/wm.safetensors")
assert all(c[k] == d[k] for k in c), "a resumed train-predictor differs from an uninterrupted one"
jc, jd = json.load(open(f"{tmp}/s2c.json")), json.load(open(f"{tmp}/s2d.json"))
assert jc["windows_seen"] == jd["windows_seen"] == 6400
stop = json.load(open(f"{tmp}/s2c-stop.json"))
assert stop["stopped_by_time_limit"] is True and stop["steps"] == 4, stop
PY

# A wider predictor (--predictor-hidden): fresh, seeded, the encoder untouched, loadable by the Eigen engine.
$prism train-predictor "${s2[@]}" --predictor-hidden 48 --out "$tmp/s2w/wm.safetensors" > "$tmp/s2w.json"
$prism train-predictor "${s2[@]}" --predictor-hidden 48 --out "$tmp/s2x/wm.safetensors" --cache-dir "$tmp/s2a/latents" > /dev/null
$prism train-predictor "${s2[@]}" --predictor-hidden 48 --seed 9 --out "$tmp/s2y/wm.safetensors" --cache-dir "$tmp/s2a/latents" > /dev/null
if $prism train-predictor "${s2[@]}" --predictor-hidden 48 --init "$tmp/s2a/wm.safetensors" --out "$tmp/s2z/wm.safetensors" \
    --cache-dir "$tmp/s2a/latents" > /dev/null 2> "$tmp/err"; then
  echo "an --init of another width accepted"; exit 1
fi
grep -q "init" "$tmp/err"
# --fresh-predictor: a fresh predictor at the encoder file's own width (a width screen's control), refused with --init.
$prism train-predictor "${s2[@]}" --fresh-predictor --out "$tmp/s2f/wm.safetensors" --cache-dir "$tmp/s2a/latents" > /dev/null
if $prism train-predictor "${s2[@]}" --fresh-predictor --init "$tmp/s2a/wm.safetensors" --out "$tmp/s2g/wm.safetensors" \
    --cache-dir "$tmp/s2a/latents" > /dev/null 2> "$tmp/err"; then
  echo "--fresh-predictor with --init accepted"; exit 1
fi
grep -q "contradict" "$tmp/err"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
from safetensors_raw import header, tensors
f, meta = tensors(f"{tmp}/s2f/wm.safetensors"), header(f"{tmp}/s2f/wm.safetensors")[1]
a = tensors(f"{tmp}/s2a/wm.safetensors")
assert json.loads(meta["provenance"])["fresh_predictor"] is True
assert json.loads(meta["config"])["predictor_hidden"] == json.loads(header(f"{tmp}/s2a/wm.safetensors")[1]["config"])["predictor_hidden"]
assert any(f[k] != a[k] for k in f if k.startswith("predictor.")), "--fresh-predictor trained the encoder file's predictor"
PY
mkdir -p "$tmp/mw"
cp "$tmp/s2w/wm.safetensors" "$tmp/mw/wm.safetensors"
$prism eval --task pusht --models "$tmp/mw" --data "$tmp/train.h5" --method mppi --K 8 --planner '{"iterations":2}' --seed 5 \
  --episodes 2 --quiet --json --trace-distance > "$tmp/eval-w.json"
if $prism eval --task pusht --models "$tmp/mw" --data "$tmp/train.h5" --method mppi --episodes 1 --trace-distance 2> "$tmp/err"; then
  echo "--trace-distance without --json accepted"; exit 1
fi
grep -q -- "--trace-distance needs --json" "$tmp/err"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
from safetensors_raw import header, tensors
w, meta = tensors(f"{tmp}/s2w/wm.safetensors"), header(f"{tmp}/s2w/wm.safetensors")[1]
x, y = tensors(f"{tmp}/s2x/wm.safetensors"), tensors(f"{tmp}/s2y/wm.safetensors")
assert json.loads(meta["config"])["predictor_hidden"] == 48
assert all(w[k] == x[k] for k in w), "a widened train-predictor is not deterministic at one thread"
assert any(w[k] != y[k] for k in w if k.startswith("predictor.")), "--seed does not change the fresh predictor"
enc = tensors(f"{tmp}/full/wm.safetensors")
assert all(w[k] == enc[k] for k in enc if k.startswith(("encoder.", "projector."))), "widening changed the frozen encoder"
assert json.loads(meta["provenance"])["fresh_predictor"] is True
ew = json.load(open(f"{tmp}/eval-w.json"))["episodes"]
assert len(ew) == 2
for e in ew:  # --trace-distance: the distance before each plan call, then the final one
    assert len(e["distance_at_plan"]) == e["plan_calls"] + 1 and e["distance_at_plan"][-1] == e["final_distance"], e
PY

# The planner's own data, and prism eval on the same pairs.
mkdir -p "$tmp/m"
cp "$tmp/s2a/wm.safetensors" "$tmp/m/wm.safetensors"
pd=(--task pusht --models "$tmp/m" --data "$tmp/train.h5" --method mppi --K 8 --planner '{"iterations":2}' --seed 5)
$prism planner-data "${pd[@]}" --episodes 6 --threads 2 --out "$tmp/pd.h5" --quiet --json > "$tmp/pd.json"
$prism eval "${pd[@]}" --episodes 6 --threads 1 --quiet --json > "$tmp/eval.json"
$prism planner-data "${pd[@]}" --episodes 6 --threads 1 --out "$tmp/pd1.h5" --quiet --json > /dev/null
cmp "$tmp/pd.h5" "$tmp/pd1.h5" || { echo "planner-data depends on --threads"; exit 1; }
$prism train-predictor "${s2[@]}" --data "$tmp/pd.h5" --out "$tmp/s2e/wm.safetensors" > "$tmp/s2e.json"
# --data-repeat: all ones is the unweighted run; a repeated set keeps its window count and changes the batches.
$prism train-predictor "${s2[@]}" --data "$tmp/pd.h5" --data-repeat 1,1 --cache-dir "$tmp/s2e/latents" --out "$tmp/s2r1/wm.safetensors" > /dev/null
$prism train-predictor "${s2[@]}" --data "$tmp/pd.h5" --data-repeat 1,3 --cache-dir "$tmp/s2e/latents" --out "$tmp/s2r3/wm.safetensors" > "$tmp/s2r3.json"
for bad in 1 0,1; do
  if $prism train-predictor "${s2[@]}" --data "$tmp/pd.h5" --data-repeat $bad --out "$tmp/x/wm.safetensors" 2> "$tmp/err"; then
    echo "--data-repeat $bad accepted"; exit 1
  fi
  grep -q "data-repeat" "$tmp/err"
done
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
pd, ev = json.load(open(f"{tmp}/pd.json")), json.load(open(f"{tmp}/eval.json"))
assert pd["episodes"] == 6 and abs(pd["success_rate"] - ev["success_rate"]) < 1e-12, (pd, ev["success_rate"])
assert pd["frames"] == sum(e["steps"] + 1 for e in ev["episodes"]), (pd["frames"], [e["steps"] for e in ev["episodes"]])
s2e = json.load(open(f"{tmp}/s2e.json"))
assert len(s2e["sources"]) == 2 and s2e["sources"][1]["frames"] == pd["frames"]
from safetensors_raw import tensors
e, r1, r3 = (tensors(f"{tmp}/{d}/wm.safetensors") for d in ("s2e", "s2r1", "s2r3"))
assert all(e[k] == r1[k] for k in e), "--data-repeat 1,1 differs from the unweighted run"
assert any(e[k] != r3[k] for k in e if k.startswith("predictor.")), "--data-repeat 1,3 changed nothing"
s2r3 = json.load(open(f"{tmp}/s2r3.json"))
assert [s["repeat"] for s in s2r3["sources"]] == [1, 3], s2r3["sources"]
assert [s["train_windows"] for s in s2r3["sources"]] == [s["train_windows"] for s in s2e["sources"]]
PY
# Bad inputs name the problem.
if $prism train-predictor --encoder "$tmp/nope.safetensors" --data "$tmp/train.h5" --out "$tmp/x/wm.safetensors" 2> "$tmp/err"; then
  echo "missing encoder accepted"; exit 1
fi
grep -q "nope.safetensors" "$tmp/err"
if $prism collect --task pusht --episodes 1 --seed 0 --out "$tmp/x.h5" --task-options '{"fricton":1}' 2> "$tmp/err"; then
  echo "unknown task option accepted"; exit 1
fi
grep -q "fricton" "$tmp/err"
echo ok
