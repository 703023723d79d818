#!/usr/bin/env bash
# prism demo --json and prism bench plan --json print valid JSON with the documented fields.
set -euo pipefail
export PYTHONPATH="$(cd "$(dirname "$0")" && pwd)${PYTHONPATH:+:$PYTHONPATH}"  # safetensors_raw.py
prism="$1"
demo=$($prism demo --seeds 2 --json)
echo "$demo" | python3 -c '
import json, sys
d = json.load(sys.stdin)
methods = {r["method"] for r in d["results"]}
assert methods == {"bc", "mppi", "mppi_warm", "cem", "prism_cem", "prism_mppi"}, methods
assert all(0 <= r["success_rate"] <= 1 for r in d["results"])
'
bench=$($prism bench plan --task-dims cube --method prism_mppi --K 8 --calls 2 --warmup 0 --no-peak --planner '{"iterations": 2}' --json)
echo "$bench" | python3 -c '
import json, sys
b = json.load(sys.stdin)
for k in ["ms_per_plan_median", "ms_per_plan_p90", "gflops", "peak_gflops", "flop_efficiency"]:
    assert k in b, k
assert b["K"] == 8 and b["J"] == 2 and b["A"] == 5
assert b["ms_per_plan_median"] > 0 and b["gflops"] > 0
'
for gemm in xsmm eigen; do
  $prism bench plan --task-dims pusht --method mppi --K 4 --calls 1 --warmup 0 --no-peak --gemm $gemm \
    --planner '{"iterations": 1, "precision": "bf16"}' --json | python3 -c '
import json, sys
b = json.load(sys.stdin)
assert b["gemm_backend"] == sys.argv[1], b
assert b["precision_requested"] == "bf16" and b["precision"] in ("bf16", "fp32"), b
if sys.argv[1] == "eigen": assert b["precision"] == "fp32", "bf16 runs only on libxsmm"
' $gemm
done

# prism bench trace: one plan call recorded as safetensors with the documented tensors and shapes.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$prism bench trace --task-dims cube --method prism_cem --K 8 --planner '{"iterations": 3}' --out "$tmp/t.safetensors" --json > /dev/null
python3 - "$tmp/t.safetensors" <<'PY'
import json, sys
from safetensors_raw import header
h, meta = header(sys.argv[1])
assert meta["format"] == "prism-plan-trace-v1", meta
t = json.loads(meta["trace"])
assert t["method"] == "prism_cem" and t["K"] == 8 and t["J"] == 3, t
N = 5 * 5 * 5  # H * B * A of cube
want = {"obs": [64, 64, 3], "goal_image": [64, 64, 3], "history": [3 * 64], "goal": [64], "init_mean": [N],
        "init_std": [N], "candidates": [3, 8, N], "costs": [3, 8], "plan": [N]}
assert {k: v["shape"] for k, v in h.items()} == want, h
PY
if $prism bench trace --method bc --out "$tmp/bc.safetensors" 2> "$tmp/err"; then echo "bc must be refused"; exit 1; fi
grep -q "bc makes no plan iterations" "$tmp/err"
if $prism bench trace --method dp --out "$tmp/dp.safetensors" 2> "$tmp/err"; then echo "dp trace must be refused"; exit 1; fi
grep -q "does not plan over a world model" "$tmp/err"
# prism bench plan --method dp: one action-chunk call (a random policy at the default sizes), no K/J/FLOPs.
$prism bench plan --task-dims cube --method dp --calls 2 --warmup 0 --no-peak --json | python3 -c '
import json, sys
j = json.load(sys.stdin)
assert j["method"] == "dp" and j["A"] == 5 and j["ddim_steps"] == 10 and j["execute"] == 25, j
assert j["ms_per_plan_median"] > j["ms_encode_median"] > 0 and j["ms_per_denoising_step_median"] > 0, j
assert j["dp_params"] > 1000000 and "K" not in j and "flop_efficiency" not in j, j
'
echo ok
