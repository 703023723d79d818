#!/usr/bin/env bash
# scripts/ship-set on a fake repository tree (its evaluate-models and model-card-v2 replaced by stubs, so it runs in
# milliseconds): it refuses a run whose shipping rule is missing or says no and a round on another encoder (a prior
# that differs), leaving models/ untouched; when the rule says ship, it keeps the shipped set and its logs first,
# replaces only the world model (prior and dp stay), removes the old set's learned-planner evaluations but not the
# oracles' before the evaluations rerun, and writes the card with the kept chain; a rerun changes nothing and never
# overwrites the kept set; round 0 takes stage 2's training curves.
set -euo pipefail
root=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
mkdir -p "$tmp/scripts" "$tmp/models/pusht" "$tmp/logs/pusht" "$tmp/logs/wm2/pusht/run" "$tmp/data" "$tmp/bin" \
  "$tmp/runs/pusht-v2/run-rounds/round-0" "$tmp/runs/pusht-v2/run-rounds/round-1" "$tmp/runs/pusht-v2/run-stage2"
cp "$root/scripts/ship-set" "$tmp/scripts/"
cat > "$tmp/scripts/evaluate-models" <<'SH'
#!/usr/bin/env bash
# stub: records the task and which evaluation logs existed when it was called, then writes a fresh one
cd "$(dirname "$0")/.."; echo "$1 $(cd logs/$1 && ls | tr '\n' ' ')" >> evaluate.calls; echo new > "logs/$1/eval-cem-K300.json"
SH
cat > "$tmp/scripts/model-card-v2" <<'SH'
#!/usr/bin/env bash
echo "card BEFORE=$BEFORE args=$*"
SH
printf '#!/bin/sh\n' > "$tmp/bin/prism"
chmod +x "$tmp/scripts/"* "$tmp/bin/prism"
# The shipped set, its logs, the run's rounds (round 1 on the same prior), stage 2's curves, the evaluation sets.
for f in wm.safetensors wm.csv wm.png prior.safetensors dp.safetensors card.md; do echo "old $f" > "$tmp/models/pusht/$f"; done
for f in eval-cem-K300 eval-mppi-K128 eval-oracle_cem-K300 eval-oracle_mppi-K128 probe probe-mppi-K128; do echo "old $f" > "$tmp/logs/pusht/$f.json"; done
for r in 0 1; do
  for f in wm.safetensors wm.csv wm.png; do echo "round $r $f" > "$tmp/runs/pusht-v2/run-rounds/round-$r/$f"; done
  cp "$tmp/models/pusht/prior.safetensors" "$tmp/runs/pusht-v2/run-rounds/round-$r/"
done
rm "$tmp/runs/pusht-v2/run-rounds/round-0/wm.csv" "$tmp/runs/pusht-v2/run-rounds/round-0/wm.png"
cp "$tmp/runs/pusht-v2/run-rounds/round-0/wm.safetensors" "$tmp/runs/pusht-v2/run-stage2/"
echo "stage2 wm.csv" > "$tmp/runs/pusht-v2/run-stage2/wm.csv"; echo "stage2 wm.png" > "$tmp/runs/pusht-v2/run-stage2/wm.png"
echo eval-v2 > "$tmp/data/pusht-eval-v2.h5"
ship() { (cd "$tmp" && PRISM="$tmp/bin/prism" BEFORE=shipped-older "$tmp/scripts/ship-set" pusht run prev stage1c 2>&1); }
unchanged() { for f in wm.safetensors prior.safetensors card.md; do grep -q "^old $f" "$tmp/models/pusht/$f" || fail "$1: models/pusht/$f changed"; done
  [ ! -e "$tmp/checkpoints" ] || fail "$1: something was kept"; }

set +e; out=$(ship); rc=$?; set -e
[ $rc = 1 ] && grep -q 'logs/wm2/pusht/run/ships.json is missing' <<<"$out" || fail "no ships.json: rc $rc, $out"
unchanged "no ships.json"
echo '{"ships": false, "chosen_round": 1}' > "$tmp/logs/wm2/pusht/run/ships.json"
set +e; out=$(ship); rc=$?; set -e
[ $rc = 1 ] && grep -q 'says the run does not ship' <<<"$out" || fail "ships false: rc $rc, $out"
unchanged "ships false"
echo '{"ships": true, "chosen_round": 1}' > "$tmp/logs/wm2/pusht/run/ships.json"
echo "another encoder's prior" > "$tmp/runs/pusht-v2/run-rounds/round-1/prior.safetensors"
set +e; out=$(ship); rc=$?; set -e
[ $rc = 1 ] && grep -q 'not behind the shipped encoder' <<<"$out" || fail "prior differs: rc $rc, $out"
unchanged "prior differs"
cp "$tmp/models/pusht/prior.safetensors" "$tmp/runs/pusht-v2/run-rounds/round-1/"

out=$(ship) || fail "ship: $out"
k=$tmp/checkpoints/pusht-v2/shipped-prev
for f in wm.safetensors prior.safetensors dp.safetensors card.md; do grep -q "^old $f" "$k/$f" || fail "kept $f is not the old set's"; done
grep -q '^old eval-cem-K300' "$tmp/logs/pusht-prev/eval-cem-K300.json" || fail "the old set's logs were not kept"
for f in wm.safetensors wm.csv wm.png; do grep -q "^round 1 $f" "$tmp/models/pusht/$f" || fail "models/pusht/$f is not round 1's"; done
for f in prior.safetensors dp.safetensors; do grep -q "^old $f" "$tmp/models/pusht/$f" || fail "models/pusht/$f changed"; done
calls=$(cat "$tmp/evaluate.calls")
grep -q '^pusht eval-oracle_cem-K300.json eval-oracle_mppi-K128.json $' <<<"$calls" ||
  fail "evaluate-models did not start from the oracles' logs alone: $calls"
[ "$(cat "$tmp/models/pusht/card.md")" = "card BEFORE=shipped-prev,shipped-older args=pusht run stage1c" ] ||
  fail "card: $(cat "$tmp/models/pusht/card.md")"
cmp -s "$tmp/data/pusht-eval.h5" "$tmp/data/pusht-eval-v2.h5" || fail "data/pusht-eval.h5 is not the v2 set"

out=$(ship) || fail "rerun: $out"
grep -q 'shipped-prev exists' <<<"$out" || fail "rerun did not say the kept set stays: $out"
grep -q "^old wm.safetensors" "$k/wm.safetensors" || fail "a rerun overwrote the kept set"
grep -q '^new' "$tmp/logs/pusht/eval-cem-K300.json" || fail "a rerun removed the new set's evaluations"

# Round 0: stage 2's model, with stage 2's curves.
rm -rf "$k" "$tmp/logs/pusht-prev"
for f in wm.safetensors prior.safetensors dp.safetensors card.md; do echo "old $f" > "$tmp/models/pusht/$f"; done
echo '{"ships": true, "chosen_round": 0}' > "$tmp/logs/wm2/pusht/run/ships.json"
out=$(ship) || fail "round 0: $out"
grep -q '^stage2 wm.csv' "$tmp/models/pusht/wm.csv" && grep -q '^round 0 wm.safetensors' "$tmp/models/pusht/wm.safetensors" ||
  fail "round 0 did not ship with stage 2's curves"
echo "ship-set: all checks passed"
