# Sourced (not run) by the long-job scripts: scripts/width-screen, scripts/stack-behind, scripts/longer-stage1,
# scripts/aggregate-rounds, scripts/data-screen.
# Each step of such a script writes one result file; a rerun skips every step whose file exists, so a script
# stopped anywhere (a session's end, a crash, MAX_MINUTES) continues where it stopped. A step's output goes to
# FILE.tmp and is moved to FILE only when the step finished, so a stopped step never leaves a partial FILE that a
# rerun would take for a finished one.
#
# The caller sets, before calling:
#   P       the prism binary;
#   SCRIPT  its own name, which starts every error message.
# Both functions end the calling script (exit) rather than return an error: a failed step must not let the steps
# after it run on a missing input.

# once FILE SUBCOMMAND ARGS...
#   `$P SUBCOMMAND ARGS... --json > FILE` unless FILE exists (pass --quiet in ARGS where the subcommand has it). A failing command exits 1 and leaves its
#   output in FILE.tmp, named in the message.
once() {
  local f=$1; shift
  [ ! -f "$f" ] || return 0
  "$P" "$@" --json > "$f.tmp" || { echo "$SCRIPT: prism $1 for $f failed (its output: $f.tmp)" >&2; exit 1; }
  mv "$f.tmp" "$f"
}

# train_or_stop FILE LABEL SUBCOMMAND ARGS...
#   A resumable trainer step (train-wm, train-predictor: ARGS carry --max-minutes and --resume): like once, except
#   that a trainer that stopped at its time limit (`stopped_by_time_limit` true in its JSON) has checkpointed but
#   not finished, so FILE stays unwritten (the JSON waits in FILE.tmp) and the calling script exits 0 with
#   "LABEL: stopped by the time limit; rerun to continue".
train_or_stop() {
  local f=$1 label=$2; shift 2
  [ ! -f "$f" ] || return 0
  "$P" "$@" --json > "$f.tmp" || { echo "$SCRIPT: prism $1 for $f failed (its output: $f.tmp)" >&2; exit 1; }
  local stopped
  stopped=$(python3 -c "import json,sys; print(1 if json.load(open(sys.argv[1])).get('stopped_by_time_limit') else 0)" "$f.tmp") \
    || { echo "$SCRIPT: prism $1 wrote no JSON to $f.tmp" >&2; exit 1; }
  if [ "$stopped" = 1 ]; then echo "$label: stopped by the time limit; rerun to continue"; exit 0; fi
  mv "$f.tmp" "$f"
}
