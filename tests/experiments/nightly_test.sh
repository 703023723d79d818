#!/usr/bin/env bash
# prism nightly end to end (embedded server, real workers, real SQLite): a fresh baseline passes
# against itself (with a different worker count), a deliberately degraded planner is caught and
# named, every run lands in the history, and bad input is a clear error (exit 2).
# The sweep uses oracle_mppi (the true simulator as the model), so it does not depend on how good
# the shipped world models are.
set -euo pipefail
prism="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/spec.json" <<'JSON'
{"experiment": "nightly-test", "title": "oracle MPPI on PushT, small",
 "sweeps": [{"name": "t/oracle", "grid": {"task": "pusht", "method": "oracle_mppi", "K": 32, "seed": [0]},
             "episodes": 40, "planner": {"iterations": 10}}]}
JSON
common=(--spec "$tmp/spec.json" --baseline "$tmp/baseline.json" --data-dir "$tmp/data" --eval-episodes 30
        --history "$tmp/history" --no-latency --quiet)

# No baseline yet: a clear error, exit 2.
set +e
"$prism" nightly "${common[@]}" --db "$tmp/0.db" > "$tmp/out0" 2> "$tmp/err0"
rc=$?
set -e
[ $rc -eq 2 ] || { echo "missing baseline: exit $rc, want 2"; cat "$tmp/err0"; exit 1; }
grep -q -- "--update-baseline" "$tmp/err0" || { echo "missing-baseline error does not say what to do"; cat "$tmp/err0"; exit 1; }

"$prism" nightly "${common[@]}" --db "$tmp/1.db" --workers 2 --update-baseline
[ -s "$tmp/baseline.json" ] || { echo "no baseline written"; exit 1; }

# Unchanged setting, another worker count: identical outcomes, exit 0.
"$prism" nightly "${common[@]}" --db "$tmp/2.db" --workers 1 --json > "$tmp/same.json"
python3 - "$tmp/same.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert not r["regression"], r["regressions"]
c = r["cells"][0]
assert c["now_only"] == 0 and c["baseline_only"] == 0, c   # bit-identical for any worker count
assert c["episodes"] == 40, c
PY

# A planner that barely searches (one iteration, a tiny sigma): caught, exit 1, the cell named.
set +e
"$prism" nightly "${common[@]}" --db "$tmp/3.db" --planner '{"iterations": 1, "sigma_pi": 0.05}' > "$tmp/degraded" 2>&1
rc=$?
set -e
[ $rc -eq 1 ] || { echo "degraded planner: exit $rc, want 1"; cat "$tmp/degraded"; exit 1; }
grep -q "REGRESSION" "$tmp/degraded" || { echo "no REGRESSION line"; cat "$tmp/degraded"; exit 1; }
grep -q "pusht oracle_mppi K=32" "$tmp/degraded" || { echo "regressed cell not named"; cat "$tmp/degraded"; exit 1; }

# History: one report per compared run, one line each in history.jsonl.
[ "$(ls "$tmp/history"/*.json | wc -l)" -eq 2 ] || { ls -la "$tmp/history"; echo "want 2 reports"; exit 1; }
[ "$(wc -l < "$tmp/history/history.jsonl")" -eq 2 ] || { cat "$tmp/history/history.jsonl"; exit 1; }
grep -q '"regression":true' <<< "$(tail -1 "$tmp/history/history.jsonl")" || { echo "history misses the regression"; exit 1; }

# Bad input: exit 2 with a message naming the problem.
set +e
"$prism" nightly "${common[@]}" --db "$tmp/4.db" --planner '{"iterations": ' 2> "$tmp/err4"
rc=$?
set -e
[ $rc -eq 2 ] && grep -q "planner" "$tmp/err4" || { echo "bad --planner: exit $rc"; cat "$tmp/err4"; exit 1; }
echo ok
