#!/usr/bin/env python3
"""A fleet of N separate processes (privauction-sim party) runs one auction over TLS on
loopback; one process is killed with SIGKILL mid-auction. Every other party must end with the
same agreed abort (same step, culprit = the killed party, same cause) within the deadline.
A run without the kill is the positive control: every party ends "ok" with its own task.

usage: check_kill.py SIM
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

ROBOTS, HELPERS, VICTIM = 3, 1, 2
VALUES = {"values": [[5, 3, 1], [2, 8, 4], [7, 1, 9]]}
RECEIVE_TIMEOUT_MS = 3000


def free_ports(n):
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def start_fleet(sim, tmp, fixed_iterations):
    ids = [f"p{i:02d}" for i in range(ROBOTS + HELPERS)]
    fleet = os.path.join(tmp, "fleet")
    subprocess.run([sim, "pki", "--dir", fleet, "--ids", ",".join(ids)], check=True)
    inp = os.path.join(tmp, "values.json")
    json.dump(VALUES, open(inp, "w"))
    ports = free_ports(len(ids))
    procs = []
    for i, pid in enumerate(ids):
        peers = ",".join(f"{q}={ports[j]}" for j, q in enumerate(ids) if j != i)
        args = [sim, "party", "--fleet-dir", fleet, "--id", pid, "--listen-port", str(ports[i]),
                "--peers", peers, "--input", inp, "--helpers", str(HELPERS),
                "--receive-timeout-ms", str(RECEIVE_TIMEOUT_MS), "--json"]
        if fixed_iterations:
            args += ["--fixed-iterations", str(fixed_iterations)]
        procs.append(subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                      text=True))
    return procs


def collect(procs, timeout):
    outs = []
    for p in procs:
        try:
            out, err = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            out, err = p.communicate()
            outs.append({"status": "HUNG"})
            continue
        try:
            outs.append(json.loads(out))
        except json.JSONDecodeError:
            outs.append({"status": f"exit {p.returncode}", "stderr": err.strip()[-300:]})
    return outs


def main():
    sim = sys.argv[1]
    tmp = tempfile.mkdtemp(prefix="privauction-kill-")
    try:
        # Positive control: no kill, every party finishes with its own task.
        outs = collect(start_fleet(sim, tmp, 0), timeout=60)
        if any(o.get("status") != "ok" for o in outs):
            print("control run failed:", [o.get("status") for o in outs])
            return 1
        tasks = [o["task"] for o in outs[:ROBOTS]]
        if sorted(tasks) != [0, 1, 2] or any(o["task"] is not None for o in outs[ROBOTS:]):
            print("control run: not one task per robot")
            return 1
        shutil.rmtree(os.path.join(tmp, "fleet"))

        # The kill: a long fixed-iteration auction, party VICTIM killed after a second.
        procs = start_fleet(sim, tmp, 3000)
        time.sleep(1.0)
        if any(p.poll() is not None for p in procs):
            print("a party ended before the kill:", [p.poll() for p in procs])
            return 1
        killed_at = time.monotonic()
        procs[VICTIM].send_signal(signal.SIGKILL)
        survivors = [p for i, p in enumerate(procs) if i != VICTIM]
        outs = collect(survivors, timeout=30)
        elapsed = time.monotonic() - killed_at
        procs[VICTIM].wait()
        statuses = [o.get("status") for o in outs]
        if any(s != "ABORTED" for s in statuses):
            print("survivors did not all abort:", statuses, outs)
            return 1
        aborts = [o["abort"] for o in outs]
        if any(a != aborts[0] for a in aborts) or aborts[0]["culprit"] != VICTIM:
            print("survivors disagree or blame the wrong party:", aborts)
            return 1
        deadline = RECEIVE_TIMEOUT_MS / 1000 + 2
        if elapsed > deadline:
            print(f"survivors took {elapsed:.1f} s, deadline {deadline} s")
            return 1
        print(f"all {len(outs)} survivors aborted with {aborts[0]} {elapsed:.2f} s after the kill")
        return 0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
