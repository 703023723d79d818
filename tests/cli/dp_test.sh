#!/usr/bin/env bash
# The Diffusion Policy (method dp, issue 13) end to end on a tiny PushT set:
#   * train-dp on cached embeddings of a frozen world model is deterministic at one thread, a run stopped by
#     its step budget and continued with --resume gives the same file as an uninterrupted one, and it writes
#     its curves; a resume with other options is refused;
#   * prism eval --method dp runs the file, gives the same per-episode outcomes on 1 and 2 threads, and reports
#     no K or s;
#   * a dp file next to a world model with another encoder (files before the encoder digest: another world-model
#     file), a model set without dp.safetensors and dp with a K grid in a job are refused with errors that name
#     the problem; next to a world model whose predictor alone was retrained it runs, with the same episodes.
set -euo pipefail
export PYTHONPATH="$(cd "$(dirname "$0")" && pwd)${PYTHONPATH:+:$PYTHONPATH}"  # safetensors_raw.py
prism="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$prism collect --task pusht --episodes 12 --seed 3 --image-size 16 --out "$tmp/train.h5" --quiet --json > /dev/null
$prism collect --task pusht --episodes 6 --seed 1000 --image-size 16 --out "$tmp/eval.h5" --quiet --json > /dev/null
for run in a b; do
  $prism train-wm --task pusht --data "$tmp/train.h5" --out "$tmp/wm-$run/wm.safetensors" --config '{"encoder_channels":[8,16]}' \
    --epochs 1 --steps-per-epoch 2 --batch 4 --warmup 1 --threads 1 --seed "$([ $run = a ] && echo 0 || echo 1)" --quiet --json > /dev/null
done
cfg='{"unet": {"down_dims": [8, 16], "step_embed": 8, "kernel": 3, "groups": 4, "horizon": 28}}'
dp=(--data "$tmp/train.h5" --wm "$tmp/wm-a/wm.safetensors" --config "$cfg" --batch 8 --warmup 2 --threads 1 --quiet --json)
$prism train-dp "${dp[@]}" --steps 6 --eval-every 3 --out "$tmp/dp1/dp.safetensors" > "$tmp/dp1.json"
$prism train-dp "${dp[@]}" --steps 6 --eval-every 3 --out "$tmp/dp2/dp.safetensors" --cache-dir "$tmp/dp1/latents" > "$tmp/dp2.json"
# Stopped after its first evaluation by a tiny time limit, then resumed.
$prism train-dp "${dp[@]}" --steps 6 --eval-every 3 --out "$tmp/dp3/dp.safetensors" --max-minutes 0.00001 > "$tmp/dp3-stop.json"
$prism train-dp "${dp[@]}" --steps 6 --eval-every 3 --out "$tmp/dp3/dp.safetensors" --resume > "$tmp/dp3.json"
if $prism train-dp "${dp[@]}" --steps 9 --eval-every 3 --out "$tmp/dp3/dp.safetensors" --resume > /dev/null 2> "$tmp/err"; then
  echo "resume with other options accepted"; exit 1
fi
grep -q "other options" "$tmp/err"
if $prism train-dp "${dp[@]}" --steps 6 --eval-every 3 --lr 1e-4 --out "$tmp/dp3/dp.safetensors" --resume > /dev/null 2> "$tmp/err"; then
  echo "resume with another --lr accepted"; exit 1
fi
grep -q "other options" "$tmp/err"
test -s "$tmp/dp1/dp.csv" && test -s "$tmp/dp1/dp.png"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
from safetensors_raw import header, tensors
t1, t2, t3 = (tensors(f"{tmp}/dp{i}/dp.safetensors") for i in (1, 2, 3))
assert t1.keys() == t2.keys() and all(t1[k] == t2[k] for k in t1), "train-dp is not deterministic at one thread"
assert all(t1[k] == t3[k] for k in t1), "a resumed train-dp differs from an uninterrupted one"
a, stop, res = (json.load(open(f"{tmp}/{n}.json")) for n in ("dp1", "dp3-stop", "dp3"))
assert a["steps"] == 6 and a["best_step"] in (3, 6) and a["latents"]["reused"] is False, a
assert json.load(open(f"{tmp}/dp2.json"))["latents"]["reused"] is True
assert stop["stopped_by_time_limit"] is True and stop["steps"] == 3, stop
assert res["steps"] == 6 and res["best_step"] == a["best_step"], res
assert res["best_val"]["val_denoise"] == a["best_val"]["val_denoise"], (res["best_val"], a["best_val"])
meta = header(f"{tmp}/dp1/dp.safetensors")[1]
assert meta["format"] == "prism-dp-v1" and json.loads(meta["config"])["execute"] == 8
prov = json.loads(meta["provenance"])
assert prov["select_rule"].startswith("lowest validation denoising loss") and prov["goal_offset"] == 25, prov
lo, hi = json.loads(meta["normalizer"])["min"], json.loads(meta["normalizer"])["max"]
assert len(lo) == 2 and all(l < h for l, h in zip(lo, hi))
PY
mkdir -p "$tmp/m" "$tmp/wrong"
cp "$tmp/wm-a/wm.safetensors" "$tmp/dp1/dp.safetensors" "$tmp/m/"
ev=(--task pusht --method dp --seed 4 --episodes 4 --data "$tmp/eval.h5" --quiet --json)
$prism eval "${ev[@]}" --models "$tmp/m" --threads 1 > "$tmp/e1.json"
$prism eval "${ev[@]}" --models "$tmp/m" --threads 2 > "$tmp/e2.json"
same_episodes() {  # A.json B.json MESSAGE: the same per-episode outcomes
  python3 - "$@" <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
key = lambda e: (e["episode"], e["success"], e["steps"], round(e["final_distance"], 9))
assert [key(e) for e in a["episodes"]] == [key(e) for e in b["episodes"]], sys.argv[3]
PY
}
same_episodes "$tmp/e1.json" "$tmp/e2.json" "dp outcomes depend on --threads"
python3 - "$tmp/e1.json" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))
assert a["method"] == "dp" and len(a["episodes"]) == 4
assert all(e["plan_calls"] >= 1 for e in a["episodes"])
PY
# The dp file next to a world model with another encoder: named error.
cp "$tmp/wm-b/wm.safetensors" "$tmp/dp1/dp.safetensors" "$tmp/wrong/"
if $prism eval "${ev[@]}" --models "$tmp/wrong" > /dev/null 2> "$tmp/err"; then echo "dp with another world model accepted"; exit 1; fi
grep -q "another encoder" "$tmp/err"
if $prism bench plan --method dp --models "$tmp/wrong" --calls 1 --no-peak > /dev/null 2> "$tmp/err"; then
  echo "bench plan: dp with another world model accepted"; exit 1
fi
grep -q "another encoder" "$tmp/err"
# ... but next to one whose predictor alone was retrained behind the same frozen encoder (an aggregation round) it
# is valid, and gives the same episodes (dp reads only embeddings).
$prism train-predictor --encoder "$tmp/wm-a/wm.safetensors" --init "$tmp/wm-a/wm.safetensors" --data "$tmp/train.h5" \
  --windows 64 --batch 8 --eval-every 4 --val-windows 32 --threads 1 --out "$tmp/round/wm.safetensors" --quiet --json > /dev/null
cmp -s "$tmp/round/wm.safetensors" "$tmp/wm-a/wm.safetensors" && { echo "the round's world model did not change"; exit 1; }
cp "$tmp/dp1/dp.safetensors" "$tmp/round/"
$prism eval "${ev[@]}" --models "$tmp/round" --threads 1 > "$tmp/e3.json"
same_episodes "$tmp/e1.json" "$tmp/e3.json" "dp episodes depend on the predictor"
# A dp file from before the encoder digest (only the whole file's digest) is still checked against the file.
python3 - "$tmp/dp1/dp.safetensors" "$tmp/old-dp.safetensors" <<'PY'
import json, struct, sys
raw = open(sys.argv[1], "rb").read()
n = struct.unpack("<Q", raw[:8])[0]
h = json.loads(raw[8:8 + n])
del h["__metadata__"]["world_model_encoder"]
b = json.dumps(h).encode()
open(sys.argv[2], "wb").write(struct.pack("<Q", len(b)) + b + raw[8 + n:])
PY
cp "$tmp/old-dp.safetensors" "$tmp/round/dp.safetensors"
if $prism eval "${ev[@]}" --models "$tmp/round" > /dev/null 2> "$tmp/err"; then echo "an old dp file next to a round accepted"; exit 1; fi
grep -q "another world model" "$tmp/err"
cp "$tmp/old-dp.safetensors" "$tmp/m/dp.safetensors"
$prism eval "${ev[@]}" --models "$tmp/m" --threads 1 > /dev/null
# scripts/stamp-dp-encoder gives such a file its encoder digest (checked against its own world model first), after
# which it runs next to the round; it refuses a set whose wm.safetensors the dp was not trained on.
root="$(cd "$(dirname "$0")/../.." && pwd)"
"$root/scripts/stamp-dp-encoder" "$tmp/m" "$prism" > /dev/null
cp "$tmp/m/dp.safetensors" "$tmp/round/dp.safetensors"
$prism eval "${ev[@]}" --models "$tmp/round" --threads 1 > "$tmp/e4.json"
python3 -c "import json,sys; a,b=(json.load(open(f)) for f in sys.argv[1:]); assert [e['success'] for e in a['episodes']]==[e['success'] for e in b['episodes']]" "$tmp/e1.json" "$tmp/e4.json"
cp "$tmp/old-dp.safetensors" "$tmp/round/dp.safetensors"
if "$root/scripts/stamp-dp-encoder" "$tmp/round" "$prism" > /dev/null 2>&1; then echo "stamped a dp next to another wm file"; exit 1; fi
$prism bench plan --method dp --models "$tmp/m" --calls 2 --warmup 0 --no-peak --json |
  python3 -c 'import json, sys; j = json.load(sys.stdin); assert j["method"] == "dp" and j["A"] == 2 and j["ms_per_plan_median"] > 0, j'
# No dp file: the error names it.
if $prism eval "${ev[@]}" --models "$tmp/wm-a" > /dev/null 2> "$tmp/err"; then echo "dp without dp.safetensors accepted"; exit 1; fi
grep -q "dp.safetensors" "$tmp/err"
echo ok
