#!/usr/bin/env python3
"""`privauction-sim auction --plan-only` in both security modes (issue 27): the plan names the
mode, and malicious mode's exact per-iteration cost (the MACs' reductions and the checks'
rounds, iteration_cost.cc) is priced above semi-honest's on both relays, within the issue's
bounds at this shape (at most 2.5 times the bytes and 1.5 times the rounds). The formula itself
is checked against the engine's counters in tests/core/iteration_cost_test.cc. And a run's
split by phase adds up to its totals. Prints one line per relay and per mode.

usage: check_plan_security.py SIM INPUT
"""
import json
import subprocess
import sys


def plan(sim, inp, relay, security):
    args = [sim, "auction", "--input", inp, "--json", "--plan-only", "--relay", relay,
            "--argmax", "tournament", "--squares", "direct", "--security", security]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=120)
    if proc.returncode != 0:
        raise SystemExit(f"exit code {proc.returncode}: {proc.stderr.strip()}")
    d = json.loads(proc.stdout)
    if d.get("security") != security or not d.get("plan_only"):
        raise SystemExit(f"the plan does not name security {security}: {d.get('security')}")
    return d["variants"]["estimate_per_iteration"]


def main():
    sim, inp = sys.argv[1], sys.argv[2]
    failures = 0
    for relay in ("all-to-all", "king"):
        semi = plan(sim, inp, relay, "semi-honest")
        mal = plan(sim, inp, relay, "malicious")
        rounds = mal["rounds"] / semi["rounds"]
        size = mal["bytes_total"] / semi["bytes_total"]
        ok = 1.0 < rounds <= 1.5 and 1.5 <= size <= 2.5 and mal["modelled_s"] > semi["modelled_s"]
        print(f"{relay}: rounds {semi['rounds']} -> {mal['rounds']} ({rounds:.2f}x), bytes "
              f"{semi['bytes_total']} -> {mal['bytes_total']} ({size:.2f}x) "
              f"{'ok' if ok else 'FAILED'}")
        failures += 0 if ok else 1
    # A run's split by phase (`phases`) adds up to its totals, in both modes.
    for security in ("semi-honest", "malicious"):
        proc = subprocess.run([sim, "auction", "--input", inp, "--json", "--security", security],
                              capture_output=True, text=True, timeout=300)
        if proc.returncode != 0:
            raise SystemExit(f"exit code {proc.returncode}: {proc.stderr.strip()}")
        d = json.loads(proc.stdout)
        names = [p["phase"] for p in d["phases"]]
        rounds = sum(p["rounds"] for p in d["phases"])
        size = sum(p["bytes_total"] for p in d["phases"])
        ok = rounds == d["rounds"] and size == d["bytes_total"] and \
            names[:2] == ["set-up", "input"] and names[-1] == "outputs" and "iterations" in names
        print(f"{security}: phases {names}, rounds {rounds} of {d['rounds']}, bytes {size} of "
              f"{d['bytes_total']} {'ok' if ok else 'FAILED'}")
        failures += 0 if ok else 1
    print("PASS" if failures == 0 else f"FAIL: {failures}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
