#!/usr/bin/env bash
# prism eval --processes on the shipped PushT models and a small evaluation set made here: the per-episode
# outcomes equal one process's (timings aside), the JSON says how it ran, and bad input names the problem.
set -euo pipefail
prism="$1"
root="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$prism collect --task pusht --episodes 12 --seed 1000 --out "$tmp/eval.h5" --quiet --json > /dev/null
ev=(eval --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --method prism_mppi --K 16
    --planner '{"iterations": 2}' --seed 4 --episodes 5 --first-episode 2 --json --quiet)
$prism "${ev[@]}" --threads 1 > "$tmp/t1.json"
$prism "${ev[@]}" --processes 3 > "$tmp/p3.json"
python3 - "$tmp/t1.json" "$tmp/p3.json" <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:])
strip = lambda r: {k: v for k, v in r.items() if "ms" not in k}
assert [strip(r) for r in a["episodes"]] == [strip(r) for r in b["episodes"]], (a["episodes"], b["episodes"])
assert [r["episode"] for r in b["episodes"]] == [2, 3, 4, 5, 6]
assert a["success_rate"] == b["success_rate"] and b["processes"] == 3 and a["processes"] == 1
assert b["ms_per_plan_mean"] > 0
PY
if $prism "${ev[@]}" --processes 2 --threads 2 > /dev/null 2>&1; then echo "--processes with --threads accepted"; exit 1; fi
if $prism eval --task pusht --data "$tmp/eval.h5" --models "$tmp/none" --episodes 2 --processes 2 > /dev/null 2> "$tmp/err"; then
  echo "missing models accepted"; exit 1
fi
grep -q "cannot open safetensors file" "$tmp/err" || { cat "$tmp/err"; exit 1; }
echo ok
