#!/usr/bin/env python3
"""scripts/lib/stats.py, the exact tests every script quotes: values worked out by hand (or the textbook's),
and the bad-input errors. Usage: stats_py_test.py REPO_ROOT."""
import math
import os
import sys

sys.path.insert(0, os.path.join(sys.argv[1], "scripts", "lib"))
from stats import discordant, fisher, mcnemar  # noqa: E402

failures = []


def check(name, got, want):
    if not math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-15):
        failures.append(f"{name}: got {got!r}, want {want!r}")


check("mcnemar no discordant pairs", mcnemar(0, 0), 1.0)
check("mcnemar 0 vs 5", mcnemar(0, 5), 2 / 32)                      # 2 * P(X = 0), X ~ Bin(5, 1/2)
check("mcnemar 5 vs 0 (symmetric)", mcnemar(5, 0), 2 / 32)
check("mcnemar 1 vs 1 clamps at 1", mcnemar(1, 1), 1.0)             # 2 * 3/4 -> 1
check("mcnemar 2 vs 8", mcnemar(2, 8), 2 * (1 + 10 + 45) / 1024)    # 2 * P(X <= 2), X ~ Bin(10, 1/2)
check("mcnemar 11 vs 29 (run C's gate)", mcnemar(11, 29),
      2 * sum(math.comb(40, i) for i in range(12)) / 2 ** 40)
check("fisher lady tasting tea 3/4 vs 1/4", fisher(3, 4, 1, 4), 17 / 35)  # Fisher (1935): 0.4857
check("fisher symmetric", fisher(1, 4, 3, 4), 17 / 35)
check("fisher all-or-nothing 4/4 vs 0/4", fisher(4, 4, 0, 4), 2 / 70)
check("fisher equal rates", fisher(5, 10, 5, 10), 1.0)
if discordant([True, True, False, False, True], [True, False, True, False, False]) != (2, 1):
    failures.append("discordant: want (2, 1) (only the first at 2 and 5, only the second at 3)")
if discordant([], []) != (0, 0):
    failures.append("discordant of no episodes: want (0, 0)")
for bad in (lambda: mcnemar(-1, 3), lambda: discordant([True], [True, False]), lambda: fisher(5, 4, 1, 4), lambda: fisher(-1, 4, 1, 4)):
    try:
        bad()
        failures.append("bad input was accepted")
    except ValueError:
        pass
print("\n".join(failures) or "stats.py: all checks passed")
sys.exit(1 if failures else 0)
