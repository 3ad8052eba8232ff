#!/usr/bin/env python3
"""Runs privauction-sim auction on INPUT and checks the JSON contract and the result.

usage: check_auction.py SIM INPUT ALGORITHM [extra sim args...]
Checks: the fields of the contract exist; the run matches the plaintext reference (when the
simulator reports it); the assignment is a matching of maximum total value
(brute force over the small input); in committee mode the split traffic figures, one client
input per robot outside the committee and, over TLS, no link between two clients; the reveals
are only the per-iteration bit (or, with --fixed-iterations, none but one "finished" bit) and
one assignment per robot, to that robot.
"""
import itertools
import json
import subprocess
import sys


def main():
    sim, path, algorithm = sys.argv[1:4]
    extra = sys.argv[4:]
    values = json.load(open(path))["values"]
    args = [sim, "auction", "--input", path, "--algorithm", algorithm, "--json"] + extra
    p = subprocess.run(args, capture_output=True, text=True, timeout=600)
    if p.returncode != 0:
        print(f"exit {p.returncode}: {p.stderr.strip()}")
        return 1
    d = json.loads(p.stdout)
    for key in ["assignment", "iterations", "rounds", "messages_per_party", "bytes_per_party",
                "wall_ms", "revealed"]:
        if key not in d:
            print(f"missing field {key}")
            return 1
    if d.get("reference_match") is False:
        print("the MPC run differs from the plaintext reference (assignment or iterations)")
        return 1
    n, m = len(values), len(values[0])
    a = d["assignment"]
    tasks = [t for t in a if t is not None]
    if len(a) != n or len(set(tasks)) != len(tasks) or len(tasks) != min(n, m):
        print(f"not a matching: {a}")
        return 1
    best = max(sum(values[i][perm[i]] for i in range(n) if perm[i] < m)
               for perm in itertools.permutations(range(max(n, m)), n))
    total = sum(values[i][t] for i, t in enumerate(a) if t is not None)
    if total != best:
        print(f"total {total} is not the optimum {best}")
        return 1
    fixed = "--fixed-iterations" in extra
    bit = "done" if algorithm == "bertsekas" else "match"
    seen = {}
    for r in d["revealed"]:
        seen[(r["label"], str(r["to"]))] = r["count"]
    want = {(f"assignment", str(i)): 1 for i in range(n)}
    if fixed:
        want[("finished", "all")] = 1
    else:
        want[(bit, "all")] = d["iterations"]
    if "derived" in extra:
        # --ell derived: the range is opened once, and it is the least that holds every value
        # (the plain rule, computed here).
        want[("value_bits", "all")] = 1
        flat = [v for row in values for v in row]
        least = next(b for b in range(2, 63)
                     if max(flat) < 2 ** (b - 1) and -min(flat) <= 2 ** (b - 1))
        if not d.get("ell_derived") or d.get("ell") != least:
            print(f"derived range {d.get('ell')} (ell_derived {d.get('ell_derived')}) != {least}")
            return 1
    if seen != want:
        print(f"reveals {seen} != expected {want}")
        return 1
    if "--committee" in extra or "--committee-ids" in extra:
        # Committee mode: the split traffic figures, and one client input per robot outside.
        for key in ["committee", "bytes_per_committee_member", "bytes_per_client",
                    "bytes_received_per_committee_member", "bytes_received_per_client"]:
            if key not in d:
                print(f"committee mode: missing field {key}")
                return 1
        clients = sum(1 for i in range(n) if i not in d["committee"])
        if d.get("client_inputs", 0) != clients:
            print(f"client inputs {d.get('client_inputs')} != {clients} robots outside")
            return 1
        if clients and not 0 < d["bytes_per_client"] < d["bytes_per_committee_member"]:
            print("a client should send something, and less than a member")
            return 1
        if "tls" in d:
            # Over TLS two clients keep no link: C (C - 1) / 2 among the members, C per client.
            C, outside = len(d["committee"]), d["clients"]
            want_links = C * (C - 1) // 2 + outside * C
            if d["tls"]["links"] != want_links:
                print(f"tls links {d['tls']['links']} != {want_links} (no client-client links)")
                return 1
    print(json.dumps({k: d[k] for k in ["assignment", "iterations", "rounds", "bytes_per_party"]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
