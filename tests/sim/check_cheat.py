#!/usr/bin/env python3
"""The cheating-party test hook of privauction-sim (issue 27): for each relay (and the paper's
auction with either match test, and committee mode) and each cheat phase, `privauction-sim auction --security malicious --test-cheat-party P --test-cheat-at PHASE`
on a five-robot input must leave no honest robot with a wrong task, and a cheat that changed
something must end in the integrity abort on every honest party. Prints one line per run.
(The semi-honest contrast, a cheat that delivers wrong tasks undetected, is the in-process test
MaliciousAuction.TheAdditiveAttackThatWorksInSemiHonestModeIsCaught.)

usage: check_cheat.py SIM INPUT
"""
import json
import subprocess
import sys

PHASES = ["input", "mul", "reshare", "king", "open", "bits", "match", "output"]


def run(sim, args):
    proc = subprocess.run([sim] + args, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise SystemExit(f"exit code {proc.returncode}: {proc.stderr.strip()}")
    return json.loads(proc.stdout)


def main():
    sim, inp = sys.argv[1], sys.argv[2]
    failures = 0
    # The Bertsekas auction on both relays, the paper's auction (exact match test on the king
    # relay, the Schwartz-Zippel test with full-field entries all-to-all: no false "no match",
    # so the reference's iterations are the run's), and
    # committee mode (members 0, 2 and the helper 5; robots 1, 3 and 4 are clients: a client
    # cheats only in its input, a member everywhere, its output shares to the clients too).
    # The paper's reference needs the (test-only) noise opened.
    committee = ["--helpers", "1", "--committee-ids", "0,2,5"]
    for algorithm, relay, extra, cheaters in (
            ("bertsekas", "all-to-all", [], ((1, 0), (3, 2))),
            ("bertsekas", "king", [], ((1, 0), (3, 2))),
            ("paper", "king", ["--check-reference"], ((1, 0), (3, 2))),
            ("paper", "all-to-all", ["--check-reference", "--match", "schwartz-zippel",
                                     "--sz-entries", "full"], ((2, 0), (4, 3))),
            ("bertsekas", "king", committee, ((1, 0), (2, 0)))):
        mode = "committee" if extra == committee else "all"
        label = "paper-sz" if "schwartz-zippel" in extra else algorithm
        for phase in PHASES:
            if phase == "king" and relay != "king":
                continue
            for party, occurrence in cheaters:
                d = run(sim, ["auction", "--input", inp, "--json", "--security", "malicious",
                              "--algorithm", algorithm, "--relay", relay,
                              "--test-cheat-party", str(party),
                              "--test-cheat-at", phase, "--test-cheat-occurrence",
                              str(occurrence), "--test-cheat-delta", "12345"] + extra)
                c = d["test_cheat"]
                ok = d["no_wrong_task"] and c["honest_wrong_tasks"] == 0
                if c["applied"] and mode == "all":
                    ok = ok and c["honest_integrity_aborts"] == c["honest_parties"]
                elif c["applied"]:
                    # A client that got its (checked) task before the cheat keeps it and leaves;
                    # every other honest party aborts with the integrity error.
                    ok = ok and c["honest_integrity_aborts"] > 0 and \
                        c["honest_aborted"] == c["honest_integrity_aborts"]
                print(f"{label:9} {mode:9} {relay:10} {phase:8} party {party} round {occurrence}: "
                      f"applied {c['applied']}, {c['honest_integrity_aborts']} of "
                      f"{c['honest_parties']} honest parties aborted (integrity), "
                      f"{c['honest_wrong_tasks']} wrong tasks; {c.get('abort', '')}")
                if not ok:
                    failures += 1
    print("PASS" if failures == 0 else f"FAIL: {failures} runs")
    return 0 if failures == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
