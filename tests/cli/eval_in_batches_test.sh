#!/usr/bin/env bash
# scripts/eval-in-batches on the shipped PushT models and a small evaluation set made here: the merged batches hold
# the same per-episode outcomes as one prism eval over all the episodes, a rerun only merges (batch files present are
# kept), a part run with other settings is refused by name, and the script's own flags are refused in the eval args.
set -euo pipefail
prism="$1"
root="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$prism collect --task pusht --episodes 8 --seed 1000 --out "$tmp/eval.h5" --quiet --json > /dev/null
args=(--task pusht --method mppi --K 8 --seed 3 --models "$root/models/pusht" --data "$tmp/eval.h5"
      --planner '{"iterations": 2}' --threads 1)
$prism eval "${args[@]}" --episodes 5 --json --quiet > "$tmp/full.json"
PRISM=$prism "$root/scripts/eval-in-batches" "$tmp/merged.json" 5 2 -- "${args[@]}" > "$tmp/log"
ls "$tmp/merged.json.parts" | sort > "$tmp/parts"
printf 'e0.json\ne2.json\ne4.json\n' | cmp - "$tmp/parts"
python3 - "$tmp" <<'PY'
import json, sys
t = sys.argv[1]
a, b = (json.load(open(f"{t}/{n}.json")) for n in ("full", "merged"))
same = lambda e: {k: v for k, v in e.items() if not k.startswith("ms_") and not k.startswith("prior_ms")}
assert [same(e) for e in a["episodes"]] == [same(e) for e in b["episodes"]], "batched episodes differ from one run"
assert [e["episode"] for e in b["episodes"]] == list(range(5)), [e["episode"] for e in b["episodes"]]
assert b["success_rate"] == a["success_rate"] and b["first_episode"] == 0 and len(b["batches"]) == 3, b["batches"]
assert b["planner"] == a["planner"] and b["K"] == a["K"] and b["seed"] == a["seed"]
PY
# A rerun runs nothing (the parts are there) and merges the same document.
cp "$tmp/merged.json" "$tmp/first.json"
PRISM=$prism "$root/scripts/eval-in-batches" "$tmp/merged.json" 5 2 -- "${args[@]}" > "$tmp/log2"
! grep -q "batch " "$tmp/log2"
cmp "$tmp/merged.json" "$tmp/first.json"
# A part from other settings is named, not merged.
other=("${args[@]}"); other[5]=4  # --K 8 -> --K 4
$prism eval "${other[@]}" --first-episode 2 --episodes 2 --json --quiet > "$tmp/merged.json.parts/e2.json"
if PRISM=$prism "$root/scripts/eval-in-batches" "$tmp/merged.json" 5 2 -- "${args[@]}" 2> "$tmp/err"; then
  echo "a part with other settings was merged" >&2; exit 1
fi
grep -q "e2.json was run with other settings (K" "$tmp/err"
if PRISM=$prism "$root/scripts/eval-in-batches" "$tmp/x.json" 5 2 -- "${args[@]}" --json 2> "$tmp/err"; then
  echo "--json in the eval args was accepted" >&2; exit 1
fi
grep -q -- "--json is set by this script" "$tmp/err"
echo "eval-in-batches: all checks passed"
