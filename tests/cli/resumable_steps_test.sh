#!/usr/bin/env bash
# scripts/lib/resumable-steps.sh, the helper behind every long-job script's "a rerun continues where it stopped",
# driven by a fake prism (so it runs in milliseconds): once writes FILE only when the command succeeded and skips
# a FILE that exists; a failed command exits 1, names its output and leaves no FILE; train_or_stop keeps a
# trainer's JSON out of FILE while the trainer stopped at its time limit (the script exits 0 with the label) and
# moves it in once the trainer finished.
set -euo pipefail
root=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# The fake prism: prints its arguments as JSON; "fail" exits 3; "stop" reports a run stopped by the time limit.
cat > "$tmp/prism" <<'PY'
#!/usr/bin/env python3
import json, sys
args = sys.argv[1:]
echo = open(sys.argv[0] + ".calls", "a"); echo.write(" ".join(args) + "\n"); echo.close()
if args[0] == "fail":
    print("partial"); sys.exit(3)
print(json.dumps({"args": args, "stopped_by_time_limit": args[0] == "stop"}))
PY
chmod +x "$tmp/prism"
run() {  # run SNIPPET: a fresh bash that sources the helper, as the scripts do
  (cd "$tmp" && P="$tmp/prism" SCRIPT=test bash -euo pipefail -c "source '$root/scripts/lib/resumable-steps.sh'; $1")
}
fail() { echo "FAIL: $*" >&2; exit 1; }

run 'once a.json eval --K 3'
python3 -c "import json,sys; a=json.load(open('$tmp/a.json'))['args']; sys.exit(a != ['eval','--K','3','--json'])" \
  || fail "once did not write the command's JSON"
[ ! -e "$tmp/a.json.tmp" ] || fail "once left a.json.tmp behind"
run 'once a.json eval --K 4'
grep -q '"3"' "$tmp/a.json" || fail "once reran a step whose file exists"
[ "$(grep -c '^eval' "$tmp/prism.calls")" = 1 ] || fail "once called prism for a finished step"

set +e; out=$(run 'once b.json fail; echo after' 2>&1); rc=$?; set -e
[ $rc = 1 ] || fail "a failed step exited $rc, not 1"
[ ! -e "$tmp/b.json" ] || fail "a failed step wrote b.json"
grep -q 'test: prism fail for b.json failed (its output: b.json.tmp)' <<<"$out" || fail "message: $out"
! grep -q after <<<"$out" || fail "the script went on after a failed step"

set +e; out=$(run 'train_or_stop c.json "pusht stage 2" stop --resume; echo after' 2>&1); rc=$?; set -e
[ $rc = 0 ] || fail "a trainer stopped by its time limit exited $rc, not 0"
[ ! -e "$tmp/c.json" ] && [ -f "$tmp/c.json.tmp" ] || fail "a stopped trainer's JSON must wait in c.json.tmp"
grep -q 'pusht stage 2: stopped by the time limit; rerun to continue' <<<"$out" || fail "message: $out"
! grep -q after <<<"$out" || fail "the script went on past a stopped trainer"

run 'train_or_stop c.json "pusht stage 2" train-predictor --resume'
[ -f "$tmp/c.json" ] && [ ! -e "$tmp/c.json.tmp" ] || fail "a finished trainer's JSON was not moved into c.json"
grep -q train-predictor "$tmp/c.json" || fail "c.json is not the finished run's"
echo "resumable-steps: all checks passed"
