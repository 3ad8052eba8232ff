#!/usr/bin/env python3
"""Valuation rows for the system test, and the check of the robots' results against an exact
optimum found by brute force over every assignment (independent of the auction code).

  rows.py make SEED N            prints N rows of N values, one row per robot, comma-separated
  rows.py check SEED N R1 ... RN  checks each robot's `privauctionctl result --json` file

Values are drawn from [20000, 32000) so that a test can look for them in the logs without
matching ordinary numbers, and are redrawn until the optimum is unique.
"""
import itertools
import json
import random
import sys


def rows(seed: int, n: int) -> list[list[int]]:
    rng = random.Random(seed)
    while True:
        m = [[rng.randrange(20000, 32000) for _ in range(n)] for _ in range(n)]
        best = optimum_values(m)
        if best[0] > best[1]:
            return m


def optimum_values(m: list[list[int]]) -> tuple[int, int]:
    """The best and the second-best total over every assignment of robots to tasks."""
    totals = sorted((sum(m[i][p[i]] for i in range(len(m)))
                     for p in itertools.permutations(range(len(m)))), reverse=True)
    return totals[0], totals[1] if len(totals) > 1 else totals[0] - 1


def optimum(m: list[list[int]]) -> tuple[int, ...]:
    n = len(m)
    return max(itertools.permutations(range(n)), key=lambda p: sum(m[i][p[i]] for i in range(n)))


def check(seed: int, n: int, files: list[str]) -> int:
    m = rows(seed, n)
    want = optimum(m)
    bad = 0
    for i, path in enumerate(files):
        with open(path, encoding="utf-8") as f:
            got = json.load(f)
        if got.get("state") != "assigned" or got.get("task") != want[i]:
            # Which task it got or should have got stays unprinted (an assignment is a secret).
            print(f"robot {i + 1}: not its task of the optimum (state {got.get('state')})",
                  file=sys.stderr)
            bad += 1
    if bad == 0:
        print(f"every robot got its task of the unique optimum ({n} robots)")
    return 1 if bad else 0


def main() -> int:
    if len(sys.argv) >= 4 and sys.argv[1] == "make":
        for row in rows(int(sys.argv[2]), int(sys.argv[3])):
            print(",".join(map(str, row)))
        return 0
    if len(sys.argv) >= 5 and sys.argv[1] == "check":
        n = int(sys.argv[3])
        if len(sys.argv) != 4 + n:
            print("rows.py check: need one result file per robot", file=sys.stderr)
            return 2
        return check(int(sys.argv[2]), n, sys.argv[4:])
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
