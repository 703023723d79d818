#!/usr/bin/env bash
# prism reproduce end to end on a tiny experiment (embedded server, real workers, real SQLite, the
# shipped PushT models): the document, plots and outcomes are written; running again resumes from
# the database with the same outcomes; --from rebuilds the same document without running.
set -euo pipefail
prism="$1"
src="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/sweeps"
cat > "$tmp/sweeps/main.json" <<'JSON'
{"experiment": "main", "title": "tiny",
 "sweeps": [{"name": "t/main", "grid": {"task": "pusht", "method": ["bc", "mppi", "prism_mppi"], "K": 32, "seed": [0, 1]},
             "episodes": 3}]}
JSON
args=(--sweeps "$tmp/sweeps" --paper "$src/bench/paper-numbers.json" --models-dir "$src/models" --data-dir "$tmp/data"
      --eval-episodes 20 --db "$tmp/r.db" --no-bench --quiet)
"$prism" reproduce "${args[@]}" --out "$tmp/doc/REPRODUCTION.md" --json > "$tmp/run1.json"
for f in REPRODUCTION.md reproduction/outcomes.json reproduction/run.json reproduction/success-vs-K-pusht.svg; do
  [ -s "$tmp/doc/$f" ] || { echo "missing $f"; ls -R "$tmp/doc"; exit 1; }
done
grep -q "## 1. Main result" "$tmp/doc/REPRODUCTION.md"
grep -q "## 6. The paper's claims, checked" "$tmp/doc/REPRODUCTION.md"
cp "$tmp/doc/reproduction/outcomes.json" "$tmp/outcomes1.json"

# Again on the same database: the sweeps are found, not re-run, and the outcomes are the same.
"$prism" reproduce "${args[@]}" --out "$tmp/doc/REPRODUCTION.md" --json > "$tmp/run2.json"
python3 - "$tmp/run1.json" "$tmp/run2.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert len(a["claims"]) == 7, a["claims"]
assert a["run"]["episodes_total"] == 2 * 3 * 3, a["run"]
assert all(s["created"] for s in a["run"]["sweeps"]), a["run"]["sweeps"]
assert b["run"]["reused"] and not any(s["created"] for s in b["run"]["sweeps"]), b["run"]["sweeps"]
PY
cmp "$tmp/outcomes1.json" "$tmp/doc/reproduction/outcomes.json"

# --from: the same document from the saved outcomes, nothing run.
mkdir -p "$tmp/doc2"
"$prism" reproduce --sweeps "$tmp/sweeps" --paper "$src/bench/paper-numbers.json" --models-dir "$src/models" \
  --from "$tmp/doc/reproduction/outcomes.json" --out "$tmp/doc2/REPRODUCTION.md" --quiet
cmp "$tmp/doc/REPRODUCTION.md" "$tmp/doc2/REPRODUCTION.md"

# The reference protocol (pairs from a training set made here): its own files, its name in the header and the
# sweeps; then the heldout document with the reference main table beside it.
"$prism" reproduce "${args[@]}" --protocol reference --train-episodes 12 --out "$tmp/doc/REPRODUCTION-ref.md" --json > "$tmp/ref.json"
[ -s "$tmp/doc/reproduction-reference/outcomes.json" ] || { ls -R "$tmp/doc"; exit 1; }
[ -s "$tmp/data/pusht-train.h5" ] || { echo "no training set made"; exit 1; }
grep -q "| evaluation protocol (docs/protocols.md) | reference |" "$tmp/doc/REPRODUCTION-ref.md"
python3 - "$tmp/ref.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["run"]
assert r["protocol"]["mode"] == "reference", r.get("protocol")
assert all("protocol:" in s["name"] for s in r["sweeps"]), [s["name"] for s in r["sweeps"]]
PY
"$prism" reproduce --sweeps "$tmp/sweeps" --paper "$src/bench/paper-numbers.json" --models-dir "$src/models" \
  --from "$tmp/doc/reproduction/outcomes.json" --beside "$tmp/doc/reproduction-reference/outcomes.json" \
  --out "$tmp/doc2/REPRODUCTION.md" --quiet
grep -q "### The main table under both protocols" "$tmp/doc2/REPRODUCTION.md"
if "$prism" reproduce "${args[@]}" --protocol paper --out "$tmp/x.md" 2> "$tmp/err"; then echo "bad protocol accepted"; exit 1; fi
grep -q -- "--protocol must be heldout, reference" "$tmp/err" || { cat "$tmp/err"; exit 1; }

# Bad input names the problem.
if "$prism" reproduce "${args[@]}" --only nope --out "$tmp/x.md" 2> "$tmp/err"; then echo "unknown experiment accepted"; exit 1; fi
grep -q "no experiment named 'nope'" "$tmp/err" || { cat "$tmp/err"; exit 1; }
echo ok
