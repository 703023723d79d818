#!/usr/bin/env bash
# scripts/candidate-rounds end to end on a tiny budget (the shipped PushT models, a 12-episode training set made here,
# 2 check episodes, 1 probe pair, 64 fine-tune windows): round 1's candidate set holds PAIRS x 4 iterations x
# CANDIDATES episodes, the fine-tune lists it REPEAT times, the table carries both rounds and both rules, the paired
# McNemar count agrees with the check files, a rerun runs nothing, and a bad task is refused by name.
set -euo pipefail
prism="$1"
root="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$prism collect --task pusht --episodes 12 --seed 3 --out "$tmp/train.h5" --quiet --json > /dev/null
export PRISM="$prism" ROUNDS=1 CAND_SEEDS=5 PAIRS=1 CANDIDATES=2 REPEAT=3 WINDOWS=64 BATCH=8 CHECK_N=2 FRESH_SEED=7 \
  PROBE_SEED=7 PROBE_PAIRS=1 THREADS=1 RUNS="$tmp/runs" LOGS="$tmp/logs" CAND_DIR="$tmp/cand"
mkdir -p "$tmp/cand"
"$root/scripts/candidate-rounds" pusht "$root/models/pusht" "$tmp/train.h5" t > "$tmp/out.txt"
grep -q "^chosen round [01]; pooled" "$tmp/out.txt" || { cat "$tmp/out.txt"; exit 1; }
[ -z "${VERBOSE:-}" ] || cat "$tmp/out.txt"
$prism data-info --data "$tmp/cand/pusht-cand-seed5.h5" --json | python3 -c '
import json, sys
d = json.load(sys.stdin)
assert d["episodes"] == 1 * 4 * 2 and d["attributes"]["kind"] == "candidates", d
'
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
r = json.load(open(f"{tmp}/logs/rounds.json"))
assert [x["round"] for x in r["rounds"]] == [0, 1] and r["chosen_round"] in (0, 1), r
t = json.load(open(f"{tmp}/logs/round-1/train-predictor.json"))
assert [s["repeat"] for s in t["sources"]] == [1, 3], t["sources"]
assert r["rounds"][1]["candidate_train_windows"] == t["sources"][1]["train_windows"]
for row in r["rounds"]:
    assert 0 <= row["mean_check"] <= 1 and 0 <= row["mean_pooled"] <= 1 and -1 <= row["rho_model_task_median_it29"] <= 1, row
ev = lambda k, m, s: json.load(open(f"{tmp}/logs/round-{k}/check-{m}-seed{s}.json"))["episodes"]
c = r["chosen_round"]
b = sum(e1["success"] and not e0["success"] for m in ("cem", "mppi", "prism_mppi") for s in (201, 7)
        for e0, e1 in zip(ev(0, m, s), ev(c, m, s)))
assert b == r["only_new"] and (c > 0 or (r["only_new"] == r["only_base"] == 0 and not r["ships"])), r
PY
# A rerun finds every step's file and runs no prism command but the table.
ls -l --time-style=+%s%N "$tmp/logs"/round-*/*.json > "$tmp/before"
PRISM=/nonexistent/prism "$root/scripts/candidate-rounds" pusht "$root/models/pusht" "$tmp/train.h5" t > /dev/null 2> "$tmp/err" \
  && { echo "a missing binary accepted"; exit 1; }
grep -q "no prism binary" "$tmp/err"
"$root/scripts/candidate-rounds" pusht "$root/models/pusht" "$tmp/train.h5" t > /dev/null
ls -l --time-style=+%s%N "$tmp/logs"/round-*/*.json > "$tmp/after"
cmp "$tmp/before" "$tmp/after" || { echo "a rerun redid a finished step"; exit 1; }
if "$root/scripts/candidate-rounds" pushtt "$root/models/pusht" "$tmp/train.h5" t 2> "$tmp/err"; then
  echo "unknown task accepted"; exit 1
fi
grep -q "unknown task 'pushtt'" "$tmp/err"
