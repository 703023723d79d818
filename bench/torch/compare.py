#!/usr/bin/python3
"""prism's plan call against the same plan call in PyTorch eager, interleaved in one run.

For each round, task and K it runs `prism bench plan` and `plan_call.py time` back to back (one thread
each, the same safetensors files), so both see the same machine state; it reports the median over
rounds of each run's median ms per plan call, the ratio, and prism's flop_efficiency. Before timing
it checks the two implementations agree on one seeded plan call per task (`prism bench trace` +
`plan_call.py check`, 1e-4). Prints a markdown table, writes JSON with --out.

  bench/torch-compare [--tasks pusht cube] [--K 32 64 128] [--rounds 3] [--calls 30] [--method prism_mppi]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def run_json(cmd):
    """Runs cmd and parses its stdout, one JSON document (both `prism ... --json` and plan_call.py print one)."""
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT).stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--prism", default=os.path.join(ROOT, "build/cli/prism"))
    ap.add_argument("--tasks", nargs="+", default=["pusht", "cube"])
    ap.add_argument("--K", nargs="+", type=int, default=[32, 64, 128])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--calls", type=int, default=30)
    ap.add_argument("--method", default="prism_mppi")
    ap.add_argument("--planner", default="{}", help="planner overrides for both, e.g. '{\"precision\": \"bf16\"}' (prism only)")
    ap.add_argument("--out", help="write the JSON here")
    a = ap.parse_args()
    py = sys.executable
    plan_call = os.path.join(HERE, "plan_call.py")

    checks = {}
    with tempfile.TemporaryDirectory() as tmp:
        for task in a.tasks:
            trace = os.path.join(tmp, task + ".safetensors")
            subprocess.run([a.prism, "bench", "trace", "--models", "models/" + task, "--method", a.method, "--K", "32",
                            "--out", trace], check=True, capture_output=True, cwd=ROOT)
            r = subprocess.run([py, plan_call, "check", "--trace", trace], capture_output=True, text=True, cwd=ROOT)
            checks[task] = json.loads(r.stdout)
            print(f"check {task}: {'ok' if checks[task]['ok'] else 'FAILED'} {checks[task]['max_relative_error']}",
                  file=sys.stderr)
    if not all(c["ok"] for c in checks.values()):
        sys.exit("the PyTorch reference disagrees with prism: not timing")

    runs = {}
    for r in range(a.rounds):
        for task in a.tasks:
            for k in a.K:
                models = "models/" + task
                p = run_json([a.prism, "bench", "plan", "--models", models, "--method", a.method, "--K", str(k),
                              "--calls", str(a.calls), "--planner", a.planner, "--json"])
                t = run_json([py, plan_call, "time", "--models", models, "--method", a.method, "--K", str(k),
                              "--calls", str(a.calls)])
                cell = runs.setdefault(f"{task}/{k}", {"task": task, "K": k, "prism": [], "torch": [], "eff": []})
                cell["prism"].append(p["ms_per_plan_median"])
                cell["torch"].append(t["ms_per_plan_median"])
                cell["eff"].append(p["flop_efficiency"])
                cell["precision"] = p["precision"]
                print(f"round {r} {task} K={k}: prism {p['ms_per_plan_median']:.2f} ms, "
                      f"torch {t['ms_per_plan_median']:.2f} ms", file=sys.stderr)
    rows = []
    for cell in runs.values():
        pm, tm = statistics.median(cell["prism"]), statistics.median(cell["torch"])
        rows.append({"task": cell["task"], "K": cell["K"], "precision": cell["precision"], "prism_ms": pm,
                     "torch_ms": tm, "ratio": tm / pm, "flop_efficiency": statistics.median(cell["eff"]),
                     "prism_runs": cell["prism"], "torch_runs": cell["torch"]})
    print("| task | K | prism ms | PyTorch ms | PyTorch / prism | prism flop_efficiency |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['task']} | {r['K']} | {r['prism_ms']:.2f} | {r['torch_ms']:.2f} | {r['ratio']:.2f}x | "
              f"{r['flop_efficiency']:.2f} |")
    result = {"method": a.method, "rounds": a.rounds, "calls": a.calls, "planner": json.loads(a.planner),
              "checks": checks, "rows": rows, "torch": __import__("torch").__version__}
    if a.out:
        with open(a.out, "w") as f:
            json.dump(result, f, indent=2)


if __name__ == "__main__":
    main()
