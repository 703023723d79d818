#!/usr/bin/env bash
# prism probe on the shipped PushT models and a small evaluation set made here: valid JSON, every measure in its
# range, and the expert's own actions replayed from the stored simulator state reach the goal (the protocol's
# start/goal pairs are exact).
set -euo pipefail
prism="$1"
root="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$prism collect --task pusht --episodes 12 --seed 1000 --out "$tmp/eval.h5" --quiet --json > /dev/null
out=$($prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 6 --K 16 \
  --planner '{"iterations": 2}' --quiet --json)
echo "$out" | python3 -c '
import json, sys
p = json.load(sys.stdin)
assert len(p["pairs"]) == 6, len(p["pairs"])
assert p["expert_success_rate"] == 1.0, p["expert_success_rate"]
assert all(x["expert_distance"] < 1e-6 for x in p["pairs"]), [x["expert_distance"] for x in p["pairs"]]
assert -1 <= p["spearman_mean"] <= 1 and 0 <= p["success_auc"] <= 1
assert p["frames"] == 6 * 26 and 0 < p["success_frames"] < p["frames"]
for k in ["plan_below_expert", "plan_success_rate", "exploited", "plan_farther_than_start"]:
    assert 0 <= p[k] <= 1, k
assert all(x["cost_start"] >= 0 and x["cost_expert"] >= 0 and x["cost_plan"] >= 0 and x["cost_plan_reached"] >= 0
           for x in p["pairs"])
# Start and goal are 25 expert steps apart, so the start is never at the goal; the summary agrees with the pairs.
assert all(x["start_distance"] > 0 for x in p["pairs"]), [x["start_distance"] for x in p["pairs"]]
farther = sum(x["plan_distance"] > x["start_distance"] for x in p["pairs"]) / 6
assert abs(p["plan_farther_than_start"] - farther) < 1e-9, (p["plan_farther_than_start"], farther)
assert p["plan_reached_cost_ratio_median"] >= 0
# Action statistics: the PushT action box is [-1, 1]; the expert moves; the plan never leaves the box.
for x in p["pairs"]:
    assert 0 < x["expert_action_abs_mean"] <= 1 and 0 <= x["plan_action_abs_mean"] <= 1, x
    assert 0 <= x["expert_at_bound"] <= 1 and 0 <= x["plan_at_bound"] <= 1, x
assert p["protocol"] == {"goal_offset": 25, "budget": 50}, p["protocol"]  # heldout, written short
# exploited and search missed split the pairs the plan fails where the expert succeeds; the terciles cover every pair.
lost = [x for x in p["pairs"] if x["expert_success"] and not x["plan_success"]]
assert abs(p["exploited"] + p["search_missed"] - len(lost) / 6) < 1e-9, (p["exploited"], p["search_missed"], len(lost))
bins = p["by_start_distance"]
assert [b["pairs"] for b in bins] == [2, 2, 2], bins
assert all(a["start_distance_hi"] <= b["start_distance_lo"] for a, b in zip(bins, bins[1:])), bins
assert abs(sum(b["plan_success_rate"] * b["pairs"] for b in bins) / 6 - p["plan_success_rate"]) < 1e-9
# The expert rollout block by block: one error per block, the last the final prediction against the goal frame.
for x in p["pairs"]:
    e = x["expert_block_error"]
    assert len(e) == 5 and all(v >= 0 for v in e), e
    assert abs(e[-1] - x["cost_expert"]) <= 1e-5 * max(1.0, x["cost_expert"]), (e, x["cost_expert"])
assert len(p["expert_block_error_ratio_median"]) == 5
# The cost along the expert path: the last block is the goal frame itself (cost 0, the object at the goal), and
# its prediction is the final embedding of the expert rollout.
for x in p["pairs"]:
    c, cp, od = x["expert_block_cost"], x["expert_block_cost_predicted"], x["expert_block_object_distance"]
    assert len(c) == len(cp) == len(od) == 5 and min(c + cp + od) >= 0, x
    assert c[-1] == 0 and od[-1] == 0, (c, od)
    assert abs(cp[-1] - x["cost_expert"]) <= 1e-5 * max(1.0, x["cost_expert"]), (cp, x["cost_expert"])
    assert x["start_object_distance"] >= 0
for k in ["expert_block_cost_ratio_median", "expert_block_cost_predicted_ratio_median",
          "expert_block_object_distance_ratio_median"]:
    assert len(p[k]) == 5 and all(v >= 0 for v in p[k]), (k, p[k])
assert p["expert_block_cost_ratio_median"][-1] == 0 and p["expert_block_object_distance_ratio_median"][-1] == 0
'
# --candidates: the plan call's sampled candidates at its probed iterations (2 iterations: the first and the last),
# each scored by the model, by its real final frame and by the task; the nearest of the sample bounds the others.
$prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 6 --K 16 \
  --planner '{"iterations": 2}' --candidates 8 --quiet --json | python3 -c '
import json, statistics, sys
p = json.load(sys.stdin)
assert p["candidate_sample"] == 8
assert [c["iteration"] for c in p["candidates"]] == [0, 1], p["candidates"]
for x in p["pairs"]:
    assert [c["iteration"] for c in x["candidates"]] == [0, 1]
    for c in x["candidates"]:
        assert c["candidates"] == 8
        for k in ["rho_model_real", "rho_model_task", "rho_real_task"]:
            assert c[k] is None or -1 <= c[k] <= 1, (k, c)
        assert 0 <= c["task_min"] <= min(c["task_of_model_best"], c["task_of_real_best"], c["task_median"]), c
# The shipped model ranks its own candidates much as their real frames do.
rho = [c["rho_model_real"] for x in p["pairs"] for c in x["candidates"] if c["rho_model_real"] is not None]
assert len(rho) >= 6 and statistics.median(rho) > 0, rho
'
# --candidates-out: every executed candidate as a 26-frame episode (6 pairs x 2 iterations x 8); probing that file
# replays each stored candidate's actions from its stored first state and must land on its stored last frame.
$prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 6 --K 16 \
  --planner '{"iterations": 2}' --candidates 8 --candidates-out "$tmp/cand.h5" --quiet --json > /dev/null
$prism data-info --data "$tmp/cand.h5" --json | python3 -c '
import json, sys
d = json.load(sys.stdin)
assert d["episodes"] == 96 and d["frames"] == 96 * 26 and d["min_episode_length"] == 26, d
assert d["attributes"]["kind"] == "candidates" and d["attributes"]["candidate_sample"] == 8, d["attributes"]
'
$prism probe --task pusht --models "$root/models/pusht" --data "$tmp/cand.h5" --pairs 5 --K 8 \
  --planner '{"iterations": 1}' --quiet --json | python3 -c '
import json, sys
p = json.load(sys.stdin)
assert all(x["expert_distance"] < 1e-6 for x in p["pairs"]), [x["expert_distance"] for x in p["pairs"]]
'
if $prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 1 --K 8 \
    --candidates-out "$tmp/none.h5" --quiet > /dev/null 2>&1; then
  echo "probe --candidates-out without --candidates accepted"; exit 1
fi
if err=$($prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 1 --K 8 \
    --candidates 9 --quiet 2>&1); then
  echo "probe --candidates > K accepted"; exit 1
fi
echo "$err" | grep -q "candidate_sample 9 must lie in \[0, K = 8\]" || { echo "unexpected error: $err"; exit 1; }
# --second-opinion with the same file: the second model's costs are the first's (to the rounding of the plan's trip
# through the action scaler and back), so it is fooled wherever the first is.
$prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 6 --K 16 \
  --planner '{"iterations": 2}' --second-opinion "$root/models/pusht/wm.safetensors" --quiet --json |
  python3 -c '
import json, sys
p = json.load(sys.stdin)
s = p["second_opinion"]
close = lambda a, b: abs(a - b) <= 1e-5 * max(1.0, abs(b))  # the plan goes through its scaler and back: float rounding
for x in p["pairs"]:
    assert x["second_cost_expert"] == x["cost_expert"] and close(x["second_cost_plan"], x["cost_plan"]), x
    assert close(x["mean_cost_plan"], x["cost_plan"]) and close(x["mean_cost_expert"], x["cost_expert"]), x
exploited = sum(x["expert_success"] and not x["plan_success"] and x["cost_plan"] < x["cost_expert"] for x in p["pairs"])
assert s["exploited_pairs"] == exploited and s["second_not_fooled"] == 0, s
assert abs(s["second_plan_below_expert"] - p["plan_below_expert"]) < 1e-9, (s, p["plan_below_expert"])
'
# --second-opinion with --candidates: the second model and the two-model mean also rank the sampled candidates; with
# the same file both orders are the model's own (bar a near-tie the separate one-column rollout may swap).
$prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 6 --K 16 \
  --planner '{"iterations": 2}' --candidates 8 --second-opinion "$root/models/pusht/wm.safetensors" --quiet --json |
  python3 -c '
import json, sys
p = json.load(sys.stdin)
checks = [c for x in p["pairs"] for c in x["candidates"]]
assert len(checks) == 12, len(checks)
same = 0
for c in checks:
    for k in ["rho_second_task", "rho_mean_task"]:
        assert (c[k] is None) == (c["rho_model_task"] is None), c
        if c[k] is not None:
            assert abs(c[k] - c["rho_model_task"]) <= 0.1, (k, c)
    same += c["rho_mean_task"] == c["rho_model_task"] and c["task_of_mean_best"] == c["task_of_model_best"]
    assert c["task_of_second_best"] >= c["task_min"] and c["task_of_mean_best"] >= c["task_min"], c
assert same >= 10, same
for s in p["candidates"]:
    assert abs(s["rho_mean_task_median"] - s["rho_model_task_median"]) <= 0.1, s
    assert s["task_of_mean_best_ratio_median"] >= s["task_min_ratio_median"], s
'
# --readout-frames: a state read-out fitted on frames of the set, every pair's errors in the task's units.
$prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 6 --K 16 \
  --planner '{"iterations": 2}' --readout-frames 400 --quiet --json |
  python3 -c '
import json, math, sys
p = json.load(sys.stdin)
r = p["readout"]
cols = ["agent_x", "agent_y", "block_x", "block_y", "block_angle", "agent_vx", "agent_vy"]
assert r["columns"] == cols and r["angle_columns"] == [4], r
assert r["fit_frames"] + r["heldout_frames"] == 400 and min(r["fit_frames"], r["heldout_frames"]) > 100, r
# The shipped encoder sees where the block and the agent are: held-out R^2 well above chance on the pose columns.
for c in cols[:5]:
    assert 0.5 < r["heldout"][c]["r2"] <= 1 and r["heldout"][c]["mean_abs_error"] >= 0, (c, r["heldout"][c])
assert r["heldout"]["block_angle"]["mean_abs_error"] <= math.pi
for x in p["pairs"]:
    for k in ("readout_goal_error", "readout_expert_error", "readout_plan_error"):
        assert len(x[k]) == 7 and all(v >= 0 for v in x[k]) and x[k][4] <= math.pi, (k, x[k])
med = lambda v: sorted(v)[len(v) // 2] if len(v) % 2 else sum(sorted(v)[len(v) // 2 - 1:len(v) // 2 + 1]) / 2
for c, name in enumerate(cols):
    assert abs(r["goal_error_median"][name] - med([x["readout_goal_error"][c] for x in p["pairs"]])) < 1e-9, name
assert all(len(b["readout_expert_error_median"]) == 7 for b in p["by_start_distance"])
# Block by block: five blocks of seven columns; the last block is the final prediction against the goal frame.
assert len(r["expert_block_error_median"]) == 5 and all(len(b) == 7 for b in r["expert_block_error_median"]), r
for x in p["pairs"]:
    assert len(x["readout_expert_block_error"]) == 5, x
    assert all(abs(a - b) < 1e-3 for a, b in zip(x["readout_expert_block_error"][-1], x["readout_expert_error"])), x
'
if err=$($prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 1 --K 8 \
    --readout-frames 20 2>&1); then
  echo "a read-out on 20 frames accepted"; exit 1
fi
grep -q "state read-out: needs more than" <<< "$err" || { echo "unhelpful error: $err"; exit 1; }
# --real-history: pairs that start a block or more into their episode see real frames before the start; the default
# pads every slot with the start frame.
$prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 6 --K 16 \
  --planner '{"iterations": 2}' --quiet --json > "$tmp/padded.json"
$prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 6 --K 16 \
  --planner '{"iterations": 2}' --real-history --quiet --json > "$tmp/real.json"
python3 - "$tmp/padded.json" "$tmp/real.json" <<'PY'
import json, sys
padded, real = (json.load(open(f)) for f in sys.argv[1:3])
assert padded["real_history"] is False and real["real_history"] is True
assert all(x["history_frames"] == 1 for x in padded["pairs"]), [x["history_frames"] for x in padded["pairs"]]
assert all(1 <= x["history_frames"] <= 3 for x in real["pairs"])
moved = [(a, b) for a, b in zip(padded["pairs"], real["pairs"]) if b["history_frames"] > 1]
assert moved, "no pair started a block into its episode"
assert all(a["start_row"] == b["start_row"] and a["cost_start"] == b["cost_start"] for a, b in zip(padded["pairs"], real["pairs"]))
assert any(a["cost_expert"] != b["cost_expert"] for a, b in moved), "the real history changed no prediction"
for a, b in zip(padded["pairs"], real["pairs"]):
    if b["history_frames"] == 1:
        assert a["cost_expert"] == b["cost_expert"], (a, b)
PY
# Under the protocol's history 1 (only z_t) the real history keeps only the start frame: the padded run's predictions.
$prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 6 --K 16 \
  --planner '{"iterations": 2}' --protocol '{"history": 1}' --real-history --quiet --json |
  python3 -c '
import json, sys
p = json.load(sys.stdin)
padded = json.load(open(sys.argv[1]))
assert all(x["history_frames"] == 1 for x in p["pairs"]), [x["history_frames"] for x in p["pairs"]]
assert [x["cost_expert"] for x in p["pairs"]] == [x["cost_expert"] for x in padded["pairs"]]
' "$tmp/padded.json"
# A second opinion over another encoder is refused by name.
if err=$($prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 1 --K 8 \
    --second-opinion "$root/models/pusht-v1/wm.safetensors" 2>&1); then
  echo "a second opinion over another encoder accepted"; exit 1
fi
grep -q "has another encoder" <<< "$err" || { echo "unhelpful error: $err"; exit 1; }
# --protocol reaches the probe's options (its JSON reports the switches it ran under).
$prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --pairs 2 --K 8 \
  --planner '{"iterations": 1}' --protocol '{"history": 1}' --quiet --json |
  python3 -c 'import json, sys; p = json.load(sys.stdin)["protocol"]; assert p["history"] == 1 and p["mode"] == "custom", p'
# Bad input names the problem.
if err=$($prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --method oracle_mppi 2>&1); then
  echo "oracle_mppi accepted"; exit 1
fi
grep -q "makes no plan call over a world model" <<< "$err" || { echo "unhelpful error: $err"; exit 1; }
if err=$($prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --method dp 2>&1); then
  echo "dp accepted"; exit 1
fi
grep -q "dp makes no plan call" <<< "$err" || { echo "unhelpful error: $err"; exit 1; }
if err=$($prism probe --task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --protocol '{"budget": 0}' 2>&1); then
  echo "budget 0 accepted"; exit 1
fi
grep -q "protocol.budget must be an integer" <<< "$err" || { echo "unhelpful error: $err"; exit 1; }
if err=$($prism planner-data --task pusht --data "$tmp/eval.h5" --out "$tmp/pd.h5" --protocol warm 2>&1); then
  echo "planner-data --protocol warm accepted"; exit 1
fi
grep -q "must be heldout, reference or a JSON object" <<< "$err" || { echo "unhelpful error: $err"; exit 1; }
# prism distance-probe on the same set: JSON in range, the same seed gives the same numbers, a bad --goals is named.
dp_args=(--task pusht --models "$root/models/pusht" --data "$tmp/eval.h5" --frames 300 --goals 40 --seed 3 --quiet --json)
$prism distance-probe "${dp_args[@]}" > "$tmp/dp1.json"
$prism distance-probe "${dp_args[@]}" > "$tmp/dp2.json"
cmp -s "$tmp/dp1.json" "$tmp/dp2.json" || { echo "distance-probe is not deterministic"; exit 1; }
python3 - "$tmp/dp1.json" <<'EOF2'
import json, sys
p = json.load(open(sys.argv[1]))
assert p["frames"] == 300 and p["goals"] == 40 and p["match_radius"] == 20, p
assert 0 < p["goals_with_object"] <= 40 and 0 <= p["goals_with_both"] <= 40, p
for k in ["object_over_agent", "nearest_object_match", "object_match_rate"]:
    assert 0 <= p[k] <= 1, k
assert -1 <= p["spearman_object"] <= 1 and -1 <= p["spearman_agent"] <= 1, p
assert p["median_cost_all"] > 0, p
EOF2
if err=$($prism distance-probe --task pusht --data "$tmp/eval.h5" --frames 10 --goals 20 2>&1); then
  echo "distance-probe --goals > --frames accepted"; exit 1
fi
grep -q "exceeds --frames" <<< "$err" || { echo "unhelpful error: $err"; exit 1; }
echo ok
