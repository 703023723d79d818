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
# Helper processes (--processes) write the same bytes too: on PushT and on Cube (whose GL renderer is why
# processes exist), with more helpers than a round-robin can balance evenly.
$prism collect --task pusht --episodes 4 --seed 5 --image-size 16 --processes 3 --out "$tmp/p.h5" --json --quiet > "$tmp/p.json"
cmp "$tmp/a.h5" "$tmp/p.h5" || { echo "collect output depends on --processes"; exit 1; }
python3 -c "import json,sys; d=json.load(open(sys.argv[1])); assert d['processes'] == 3 and d['episodes'] == 4, d" "$tmp/p.json"
$prism collect --task cube --continue-after-goal --max-steps 40 --episodes 3 --seed 7 --image-size 16 --out "$tmp/c1.h5" --quiet
$prism collect --task cube --continue-after-goal --max-steps 40 --episodes 3 --seed 7 --image-size 16 --processes 2 \
  --out "$tmp/c2.h5" --quiet
cmp "$tmp/c1.h5" "$tmp/c2.h5" || { echo "cube collect output depends on --processes"; exit 1; }
# The image size changes the pictures only: the same seed gives the same episodes (the states every displacement is
# measured from), so a set re-collected at another size pairs with the first (scripts/stage1-screen IMAGE_SIZE).
$prism collect --task cube --continue-after-goal --max-steps 40 --episodes 3 --seed 7 --image-size 24 --out "$tmp/c3.h5" --quiet
for f in c1 c3; do $prism data-info --data "$tmp/$f.h5" --json > "$tmp/$f.json"; done
python3 - "$tmp/c1.json" "$tmp/c3.json" <<'EOF'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
assert a["attributes"]["image_size"] == 16 and b["attributes"]["image_size"] == 24, (a["attributes"], b["attributes"])
for k in ("episodes", "frames", "displacement_pairs", "mean_displacement", "median_displacement"):
    assert a[k] == b[k], (k, a[k], b[k])
EOF
if $prism collect --task pusht --episodes 2 --seed 0 --workers 2 --processes 2 --out "$tmp/x.h5" 2> "$tmp/err"; then
  echo "--workers with --processes accepted"; exit 1
fi

# An interrupted run with helper processes: no file, and no helper left behind.
$prism collect --task pusht --episodes 100000 --seed 1 --image-size 16 --processes 2 --out "$tmp/bigp.h5" --quiet 2>/dev/null &
pid=$!
for _ in $(seq 1 600); do [ -e "$tmp/bigp.h5.tmp" ] && break; sleep 0.1; done
sleep 0.5
kill -INT $pid
wait $pid 2>/dev/null && { echo "collect --processes exited 0 after SIGINT"; exit 1; }
[ ! -e "$tmp/bigp.h5" ] && [ ! -e "$tmp/bigp.h5.tmp" ] || { echo "SIGINT with --processes left a file"; exit 1; }
sleep 0.5
if pgrep -f -- "--out $tmp/bigp.h5" > /dev/null; then echo "a helper process outlived its parent"; exit 1; fi

for sig in INT KILL; do
  $prism collect --task pusht --episodes 100000 --seed 1 --image-size 16 --out "$tmp/big-$sig.h5" --quiet 2>/dev/null &
  pid=$!
  # Signal only once collection is under way (its temporary file exists): a signal that lands before the
  # handlers are installed would be ignored (background jobs of a script start with SIGINT ignored).
  for _ in $(seq 1 600); do [ -e "$tmp/big-$sig.h5.tmp" ] && break; sleep 0.1; done
  sleep 0.5
  kill -$sig $pid
  wait $pid 2>/dev/null && { echo "collect exited 0 after SIG$sig"; exit 1; }
  [ ! -e "$tmp/big-$sig.h5" ] || { echo "SIG$sig left a final file"; exit 1; }
  if [ $sig = INT ]; then [ ! -e "$tmp/big-$sig.h5.tmp" ] || { echo "SIGINT left the temporary file"; exit 1; }; fi
done

# Recipes: v1 is the old physics and pace, v2 the reference's pace with detours; both record what they set,
# and v1 equals the same settings given flag by flag (the frames do not depend on how they were named).
$prism collect --task pusht --episodes 6 --seed 2 --image-size 16 --recipe v1 --out "$tmp/v1.h5" --quiet --json > "$tmp/v1.json"
$prism collect --task pusht --episodes 6 --seed 2 --image-size 16 --noise 0.2 --task-options '{"friction":1,"clip_actions":true}' \
  --out "$tmp/v1flags.h5" --quiet --json > "$tmp/v1flags.json"
$prism collect --task pusht --episodes 6 --seed 2 --image-size 16 --recipe v2 --out "$tmp/v2.h5" --quiet --json > "$tmp/v2.json"
$prism data-info --data "$tmp/v1.h5" --data "$tmp/v2.h5" --json > "$tmp/info.json"
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
v1, v1f, v2 = (json.load(open(f"{tmp}/{n}.json")) for n in ("v1", "v1flags", "v2"))
assert v1["frames"] == v1f["frames"], (v1, v1f)
info = json.load(open(f"{tmp}/info.json"))
a1, a2 = info[0]["attributes"], info[1]["attributes"]
assert a1["recipe"] == "v1" and json.loads(a1["task_options"]) == {"friction": 1.0, "clip_actions": True}, a1
assert a2["recipe"] == "v2" and a2["expert_pace"] == 0.6 and a2["detour_probability"] == 0.5, a2
assert json.loads(a2["task_options"]) == {"friction": 0.0, "clip_actions": False}, a2
assert info[1]["mean_episode_length"] > info[0]["mean_episode_length"], info  # the slower expert takes longer
assert info[0]["displacement_pairs"] > 0 and info[0]["mean_displacement"] > 0
PY
if $prism collect --task pusht --episodes 1 --seed 0 --recipe v1 --noise 0.3 --out "$tmp/c.h5" 2> /dev/null; then
  echo "--recipe with --noise accepted"; exit 1
fi

# Bad input is a clear error.
if $prism collect --task cartpole --episodes 1 --seed 0 --out "$tmp/c.h5" 2> "$tmp/err"; then echo "unknown task accepted"; exit 1; fi
grep -q "unknown task 'cartpole'" "$tmp/err" || { cat "$tmp/err"; exit 1; }
echo ok
