#!/usr/bin/env bash
# prism demo --json and prism bench plan --json print valid JSON with the documented fields.
set -euo pipefail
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
echo ok
