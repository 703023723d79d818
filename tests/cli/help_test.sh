#!/usr/bin/env bash
# Every prism subcommand answers --help with a usage text and exit code 0.
set -euo pipefail
prism="$1"
for cmd in "" "demo" "bench" "bench plan" "collect" "eval" "probe" "reproduce" "nightly"; do
  out=$($prism $cmd --help)
  echo "$out" | grep -qi "usage" || { echo "no usage text for 'prism $cmd --help'"; exit 1; }
done
# The training commands exist only in builds with training (PRISM_WITH_TRAINING).
if $prism --help | grep -q "train-wm"; then
  for cmd in "train-wm" "train-prior" "recalibrate-wm"; do
    $prism $cmd --help | grep -qi "usage" || { echo "no usage text for 'prism $cmd --help'"; exit 1; }
  done
fi
# Bad input: an unknown method is a clear error, not a crash.
if err=$($prism bench plan --method nope --calls 1 2>&1); then echo "unknown method accepted"; exit 1; fi
echo "$err" | grep -q "unknown method 'nope'" || { echo "unhelpful error: $err"; exit 1; }
echo ok
