#!/usr/bin/env python3
"""The cheating-party test hook of privauction-sim (issue 27): for each relay and each cheat
phase, `privauction-sim auction --security malicious --test-cheat-party P --test-cheat-at PHASE`
on a five-robot input must leave no honest robot with a wrong task, and a cheat that changed
something must end in the integrity abort on every honest party. Prints one line per run.
(The semi-honest contrast, a cheat that delivers wrong tasks undetected, is the in-process test
MaliciousAuction.TheAdditiveAttackThatWorksInSemiHonestModeIsCaught.)

usage: check_cheat.py SIM INPUT
"""
import json
import subprocess
import sys

PHASES = ["input", "mul", "reshare", "king", "open", "bits", "output"]


def run(sim, args):
    proc = subprocess.run([sim] + args, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise SystemExit(f"exit code {proc.returncode}: {proc.stderr.strip()}")
    return json.loads(proc.stdout)


def main():
    sim, inp = sys.argv[1], sys.argv[2]
    failures = 0
    for relay in ("all-to-all", "king"):
        for phase in PHASES:
            if phase == "king" and relay != "king":
                continue
            for party, occurrence in ((1, 0), (3, 2)):
                d = run(sim, ["auction", "--input", inp, "--json", "--security", "malicious",
                              "--relay", relay, "--test-cheat-party", str(party),
                              "--test-cheat-at", phase, "--test-cheat-occurrence",
                              str(occurrence), "--test-cheat-delta", "12345"])
                c = d["test_cheat"]
                ok = d["no_wrong_task"] and c["honest_wrong_tasks"] == 0
                if c["applied"]:
                    ok = ok and c["honest_integrity_aborts"] == c["honest_parties"]
                print(f"{relay:10} {phase:8} party {party} round {occurrence}: "
                      f"applied {c['applied']}, {c['honest_integrity_aborts']} of "
                      f"{c['honest_parties']} honest parties aborted (integrity), "
                      f"{c['honest_wrong_tasks']} wrong tasks; {c.get('abort', '')}")
                if not ok:
                    failures += 1
    print("PASS" if failures == 0 else f"FAIL: {failures} runs")
    return 0 if failures == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
