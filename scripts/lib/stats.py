"""The exact tests the scripts quote, in one place (the C++ side has common/stats/stats.h's McNemarExact).

    import sys, os; sys.path.insert(0, os.path.join(<repo>, "scripts", "lib")); from stats import mcnemar, fisher

mcnemar(b, c): McNemar's exact test on matched binary outcomes. b = pairs where the first succeeded and the
    second failed, c = the reverse. Under H0 b ~ Binomial(b + c, 1/2); the two-sided p is
    min(1, 2 * P(X <= min(b, c))), and 1 with no discordant pairs (the same formula as McNemarExact).
discordant(first, second): over matched episodes (two equal-length lists of booleans), the pairs only the first
    solves and the pairs only the second solves: mcnemar's b and c.
fisher(a, n1, b, n2): Fisher's exact test, two-sided, of a successes in n1 against b in n2 (unmatched
    episodes): the sum of the probabilities of every table with the same margins no more likely than the
    observed one (relative tolerance 1e-9 for ties in floating point).
"""
import math


def mcnemar(b, c):
    if b < 0 or c < 0:
        raise ValueError(f"mcnemar: discordant counts must be >= 0 (got {b}, {c})")
    n = b + c
    if n == 0:
        return 1.0
    return min(1.0, 2 * sum(math.comb(n, i) for i in range(min(b, c) + 1)) / 2 ** n)


def discordant(first, second):
    if len(first) != len(second):
        raise ValueError(f"discordant: the two runs have different episode counts ({len(first)}, {len(second)})")
    return (sum(bool(x) and not bool(y) for x, y in zip(first, second)),
            sum(bool(y) and not bool(x) for x, y in zip(first, second)))


def fisher(a, n1, b, n2):
    if not (0 <= a <= n1 and 0 <= b <= n2):
        raise ValueError(f"fisher: successes must lie in [0, episodes] (got {a}/{n1}, {b}/{n2})")
    k = a + b

    def pr(x):
        return math.comb(n1, x) * math.comb(n2, k - x) / math.comb(n1 + n2, k)

    obs = pr(a)
    return min(1.0, sum(pr(x) for x in range(max(0, k - n2), min(k, n1) + 1) if pr(x) <= obs * (1 + 1e-9)))
