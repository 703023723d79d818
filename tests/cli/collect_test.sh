#!/usr/bin/env bash
# prism collect end to end on PushT: JSON summary, the same file for any --workers,
# and an interrupted run (SIGINT or SIGKILL) never leaves a file under the final name.
set -euo pipefail
prism="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

$prism collect --task pusht --episodes 4 --seed 5 --image-size 16 --workers 1 --out "$tmp/a.h5" --json --quiet > "$tmp/a.json"
$prism collect --task pusht --episodes 4 --seed 5 --image-size 16 --workers 3 --out "$tmp/b.h5" --json --quiet > "$tmp/b.json"
python3 - "$tmp/a.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["episodes"] == 4 and 0 <= d["expert_success_rate"] <= 1, d
PY
# Byte-identical files whatever the worker count (no timestamps are stored).
cmp "$tmp/a.h5" "$tmp/b.h5" || { echo "collect output depends on --workers"; exit 1; }

for sig in INT KILL; do
  $prism collect --task pusht --episodes 100000 --seed 1 --image-size 16 --out "$tmp/big-$sig.h5" --quiet 2>/dev/null &
  pid=$!
  sleep 1.5
  kill -$sig $pid
  wait $pid 2>/dev/null && { echo "collect exited 0 after SIG$sig"; exit 1; }
  [ ! -e "$tmp/big-$sig.h5" ] || { echo "SIG$sig left a final file"; exit 1; }
  if [ $sig = INT ]; then [ ! -e "$tmp/big-$sig.h5.tmp" ] || { echo "SIGINT left the temporary file"; exit 1; }; fi
done

# Bad input is a clear error.
if $prism collect --task cartpole --episodes 1 --seed 0 --out "$tmp/c.h5" 2> "$tmp/err"; then echo "unknown task accepted"; exit 1; fi
grep -q "unknown task 'cartpole'" "$tmp/err" || { cat "$tmp/err"; exit 1; }
echo ok
