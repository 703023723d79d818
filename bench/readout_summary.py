#!/usr/bin/env python3
"""Summarises `prism probe --readout-frames N --json` files of PushT in the success test's own units.

   bench/readout_summary.py PROBE.json [PROBE.json ...] [--json]

For each file: per tercile of start distance (nearest first), the medians over pairs of the 4-D position error
(agent x, y and block x, y together, the norm the success test compares with 20 px) and of the block-angle error
(degrees, against 20), for the read-out of the goal frame's own embedding (the floor), of the expert rollout's
prediction and of the plan's prediction (against the state the plan reaches), and the share of pairs whose decoded
state lies within the success test's tolerances of its truth (the goal's state; for the plan, the state it reaches); then the expert rollout block by block (blocks 1..H): the 4-D position error,
the angle error and the embedding error over the start cost (expert_block_error / cost_start), medians over all pairs
and over the far third. Standard library only."""
import json
import math
import sys

POS = slice(0, 4)  # agent_x, agent_y, block_x, block_y
ANGLE = 4          # block_angle
DEG = 180 / math.pi


def median(v):
    v = sorted(v)
    n = len(v)
    if n == 0:
        return float("nan")
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def pos4(e):
    return math.sqrt(sum(x * x for x in e[POS]))


def summarise(path):
    p = json.load(open(path))
    r = p.get("readout")
    if r is None or r["columns"][:5] != ["agent_x", "agent_y", "block_x", "block_y", "block_angle"]:
        sys.exit(f"{path}: not a PushT probe with a state read-out (--readout-frames)")
    pairs = sorted(p["pairs"], key=lambda x: x["start_distance"])
    n = len(pairs)
    if n < 3:
        sys.exit(f"{path}: {n} pairs; the terciles need at least 3")
    thirds = [pairs[n * i // 3:n * (i + 1) // 3] for i in range(3)]
    out = {"file": path, "models": p.get("models"), "pairs": n, "plan_success_rate": p["plan_success_rate"],
           "readout_heldout_r2": {c: r["heldout"][c]["r2"] for c in r["columns"][:5]}, "terciles": [], "blocks": []}
    for t in thirds:
        row = {"pairs": len(t), "plan_success_rate": sum(x["plan_success"] for x in t) / len(t)}
        for key in ("goal", "expert", "plan"):
            e = [x[f"readout_{key}_error"] for x in t]
            row[key] = {"pos4_px": median([pos4(v) for v in e]), "angle_deg": median([DEG * v[ANGLE] for v in e]),
                        "decoded_pass": sum(pos4(v) < 20 and DEG * v[ANGLE] < 20 for v in e) / len(t)}
        out["terciles"].append(row)
    blocks = len(pairs[0]["readout_expert_block_error"])
    for b in range(blocks):
        row = {"block": b + 1}
        for name, group in (("all", pairs), ("far", thirds[2])):
            e = [x["readout_expert_block_error"][b] for x in group]
            row[name] = {"pos4_px": median([pos4(v) for v in e]), "angle_deg": median([DEG * v[ANGLE] for v in e]),
                         "embedding_error_ratio": median([x["expert_block_error"][b] / x["cost_start"] for x in group
                                                          if x["cost_start"] > 0])}
        out["blocks"].append(row)
    return out


def main(argv):
    as_json = "--json" in argv
    files = [a for a in argv if a != "--json"]
    if not files:
        sys.exit(__doc__)
    rows = [summarise(f) for f in files]
    if as_json:
        print(json.dumps(rows, indent=1))
        return
    for s in rows:
        print(f"{s['file']} ({s['models']}): {s['pairs']} pairs, plan succeeds {100 * s['plan_success_rate']:.1f} %")
        print("  tercile  plan ok | floor: pos4 px, angle deg, pass | expert prediction | plan prediction")
        for i, t in enumerate(s["terciles"]):
            cells = " | ".join(f"{t[k]['pos4_px']:5.1f} {t[k]['angle_deg']:5.1f} {100 * t[k]['decoded_pass']:3.0f}%"
                               for k in ("goal", "expert", "plan"))
            print(f"  {('near', 'middle', 'far')[i]:7s} {100 * t['plan_success_rate']:5.0f} %  | {cells}")
        print("  block    all: pos4 px, angle deg, emb. error / start cost | far third: the same")
        for b in s["blocks"]:
            cells = " | ".join(f"{b[k]['pos4_px']:5.1f} {b[k]['angle_deg']:5.1f} {b[k]['embedding_error_ratio']:.3f}"
                               for k in ("all", "far"))
            print(f"  {b['block']:5d}    {cells}")


if __name__ == "__main__":
    main(sys.argv[1:])
