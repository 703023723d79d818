#!/usr/bin/env bash
# Every prism subcommand answers --help with a usage text and exit code 0.
set -euo pipefail
prism="$1"
for cmd in "" "demo" "bench" "bench plan" "collect" "eval" "probe" "planner-data" "data-info" "distance-probe" "models-digest" "reproduce" "nightly"; do
  out=$($prism $cmd --help)
  grep -qi "usage" <<< "$out" || { echo "no usage text for 'prism $cmd --help'"; exit 1; }
done
# The training commands exist only in builds with training (PRISM_WITH_TRAINING).
if grep -q "train-wm" <<< "$($prism --help)"; then
  for cmd in "train-wm" "train-prior" "recalibrate-wm"; do
    grep -qi "usage" <<< "$($prism $cmd --help)" || { echo "no usage text for 'prism $cmd --help'"; exit 1; }
  done
fi
# Bad input: an unknown method is a clear error, not a crash.
if err=$($prism bench plan --method nope --calls 1 2>&1); then echo "unknown method accepted"; exit 1; fi
grep -q "unknown method 'nope'" <<< "$err" || { echo "unhelpful error: $err"; exit 1; }
# models-digest prints what docs/api.md says a person gets from sha256sum.
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
printf abc > "$d/wm.safetensors"
printf xyz > "$d/prior.safetensors"
want=$(cd "$d" && sha256sum prior.safetensors wm.safetensors | sha256sum | cut -d' ' -f1)
got=$($prism models-digest "$d" | head -1 | cut -d' ' -f1)
[ "$got" = "$want" ] || { echo "models-digest $got, sha256sum of the manifest $want"; exit 1; }
if $prism models-digest "$d/none" 2>/dev/null; then echo "models-digest of a missing folder succeeded"; exit 1; fi
echo ok
