#!/usr/bin/env python3
"""Paired per-episode outcomes of two configurations on the same seeds: exact McNemar per task.

  bench/paired_outcomes.py --a 'runs/kernel-evidence/*-eigen-old.json' --b 'runs/kernel-evidence/*-xsmm.json' [--json]

Each file is `prism eval --json` output (one task, method, K and seed). Episodes pair by (task, seed,
episode); b01 counts episodes that fail under A and succeed under B, b10 the reverse; the two-sided
exact McNemar p is 2 * P(Binomial(b01 + b10, 1/2) <= min(b01, b10)), capped at 1.
"""
import argparse
import glob
import json
import math


def mcnemar(b01, b10):
    n = b01 + b10
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(min(b01, b10) + 1)) / 2.0 ** n
    return min(1.0, 2.0 * tail)


def load(pattern):
    out = {}
    for path in sorted(glob.glob(pattern)):
        d = json.load(open(path))
        for e in d["episodes"]:
            out[(d["task"], d["seed"], e["episode"])] = bool(e["success"])
    if not out:
        raise SystemExit(f"no eval files match {pattern!r}")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--a", required=True, help="glob of configuration A's eval JSON files")
    ap.add_argument("--b", required=True, help="glob of configuration B's")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    a, b = load(args.a), load(args.b)
    keys = sorted(set(a) & set(b))
    rows = []
    for task in sorted({k[0] for k in keys}):
        ks = [k for k in keys if k[0] == task]
        b01 = sum(1 for k in ks if not a[k] and b[k])
        b10 = sum(1 for k in ks if a[k] and not b[k])
        rows.append({"task": task, "episodes": len(ks), "seeds": sorted({k[1] for k in ks}),
                     "success_a": sum(a[k] for k in ks) / len(ks), "success_b": sum(b[k] for k in ks) / len(ks),
                     "same_outcome": sum(a[k] == b[k] for k in ks) / len(ks), "b01": b01, "b10": b10,
                     "mcnemar_p": mcnemar(b01, b10)})
    if args.json:
        print(json.dumps({"a": args.a, "b": args.b, "tasks": rows}, indent=2))
        return
    print("| task | episodes (seeds) | success A | success B | same outcome | A fail, B succeed | A succeed, B fail | McNemar p |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['task']} | {r['episodes']} ({', '.join(map(str, r['seeds']))}) | {100 * r['success_a']:.1f} % | "
              f"{100 * r['success_b']:.1f} % | {100 * r['same_outcome']:.1f} % | {r['b01']} | {r['b10']} | {r['mcnemar_p']:.3g} |")


if __name__ == "__main__":
    main()
