#!/usr/bin/env python3
"""A fleet of N separate processes (privauction-sim party) runs one auction over TLS on
loopback with the default failure detection (doc/threat-model.md, "Failures"), except a short
dead-after and progress bound so that the test is quick. One party fails mid-auction:

  kill   SIGKILL: its TCP connections close; the others abort at once (cause UNAVAILABLE)
  stop   SIGSTOP: its TCP connections stay open and nothing arrives; the others abort after
         dead-after (UNAVAILABLE)
  stall  the test hook --test-stall-at-step: its process and links stay alive and keep
         heartbeating, it never sends that step's data; everyone, the stalled party included,
         aborts at the progress bound (DEADLINE_EXCEEDED)

Every party that can still report must end with the same agreed abort (same step, culprit =
the failed party, same cause) within its bound. A run without a fault is the positive control:
every party ends "ok" with its own task.

  defaults N   no fault: N robot processes, an N x N ride-share instance (robots and rides
         on a 0..100 grid, value = rounded distance), every option at its default; all must
         finish with one distinct task each, together an exact optimum; prints the wall time and
         each process's CPU time and peak resident memory

usage: check_kill.py SIM [kill|stop|stall|defaults N]
"""
import json
import os
import random
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

ROBOTS, HELPERS, VICTIM = 3, 1, 2
VALUES = {"values": [[5, 3, 1], [2, 8, 4], [7, 1, 9]]}
DEAD_AFTER_MS = 3000
PROGRESS_MS = 4000
STALL_AT_STEP = 40
GRACE_S = 2.0  # abort grace, process start-up and polling


def free_ports(n):
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def start_fleet(sim, tmp, fixed_iterations, stall=False):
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
                "--dead-after-ms", str(DEAD_AFTER_MS), "--heartbeat-ms", "500",
                "--progress-ms", str(PROGRESS_MS), "--json"]
        if stall and i == VICTIM:
            args += ["--test-stall-at-step", str(STALL_AT_STEP)]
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


def watch_stderr(procs):
    """Reads every party's stderr in the background; an Event per party is set once it says its
    session is set up (the auction is running)."""
    started = [threading.Event() for _ in procs]

    def read(i, p):
        for line in p.stderr:
            if "session set up, auction running" in line:
                started[i].set()
    for i, p in enumerate(procs):
        threading.Thread(target=read, args=(i, p), daemon=True).start()
    return started


def collect_watched(procs, timeout):
    """As collect(), for parties whose stderr watch_stderr() reads."""
    outs = []
    until = time.monotonic() + timeout
    for p in procs:
        try:
            p.wait(timeout=max(0.1, until - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
            outs.append({"status": "HUNG"})
            continue
        try:
            outs.append(json.loads(p.stdout.read()))
        except json.JSONDecodeError:
            outs.append({"status": f"exit {p.returncode}"})
    return outs


def same_abort(outs, cause):
    """Every output is ABORTED with one agreed abort naming VICTIM with `cause`, else None."""
    statuses = [o.get("status") for o in outs]
    if any(s != "ABORTED" for s in statuses):
        print("not every party aborted:", statuses, outs)
        return None
    aborts = [o["abort"] for o in outs]
    if any(a != aborts[0] for a in aborts) or aborts[0]["culprit"] != VICTIM:
        print("the parties disagree or blame the wrong party:", aborts)
        return None
    if aborts[0]["cause"] != cause:
        print(f"cause {aborts[0]['cause']}, expected {cause}")
        return None
    return aborts[0]


def check_signal(sim, tmp, sig):
    # A long fixed-iteration auction; party VICTIM gets `sig` half a second after every party
    # has set up the session (a loaded machine can take many seconds to get there).
    procs = start_fleet(sim, tmp, 3000)
    started = watch_stderr(procs)
    until = time.monotonic() + 120
    for e in started:
        e.wait(timeout=max(0.1, until - time.monotonic()))
    if not all(e.is_set() for e in started):
        print("not every party set up the session within 120 s")
        for p in procs:
            p.kill()
        return 1
    time.sleep(0.5)
    if any(p.poll() is not None for p in procs):
        print("a party ended before the fault:", [p.poll() for p in procs])
        return 1
    fault_at = time.monotonic()
    procs[VICTIM].send_signal(sig)
    survivors = [p for i, p in enumerate(procs) if i != VICTIM]
    outs = collect_watched(survivors, timeout=60)
    elapsed = time.monotonic() - fault_at
    procs[VICTIM].kill()  # a stopped process is killed too (SIGKILL ends it while stopped)
    procs[VICTIM].wait()
    abort = same_abort(outs, "UNAVAILABLE")
    if abort is None:
        return 1
    bound = DEAD_AFTER_MS / 1000 + GRACE_S
    if elapsed > bound:
        print(f"survivors took {elapsed:.1f} s, bound {bound} s")
        return 1
    if sig == signal.SIGSTOP and elapsed < 0.8 * DEAD_AFTER_MS / 1000:
        print(f"aborted {elapsed:.1f} s after SIGSTOP: before dead-after, so not by that rule")
        return 1
    name = "SIGKILL" if sig == signal.SIGKILL else "SIGSTOP"
    print(f"all {len(outs)} survivors aborted with {abort} {elapsed:.2f} s after {name} "
          f"(dead-after {DEAD_AFTER_MS} ms)")
    return 0


def check_stall(sim, tmp):
    # Party VICTIM hangs at step STALL_AT_STEP with its links up; everyone else waits for it.
    started = time.monotonic()
    procs = start_fleet(sim, tmp, 3000, stall=True)
    outs = collect(procs, timeout=120)
    elapsed = time.monotonic() - started
    abort = same_abort(outs, "DEADLINE_EXCEEDED")
    if abort is None:
        return 1
    if abort["step"] < STALL_AT_STEP:
        print(f"aborted at step {abort['step']}, before the stall at {STALL_AT_STEP}")
        return 1
    bound = PROGRESS_MS / 1000
    if not bound <= elapsed <= bound + 20:
        print(f"ended {elapsed:.1f} s after the start; progress bound {bound} s")
        return 1
    print(f"all {len(outs)} parties (the stalled one too) aborted with {abort} {elapsed:.2f} s "
          f"after the start (progress bound {PROGRESS_MS} ms, stall at step {STALL_AT_STEP})")
    return 0


def ride_share(n, seed):
    rng = random.Random(seed)
    robots = [(rng.randint(0, 100), rng.randint(0, 100)) for _ in range(n)]
    rides = [(rng.randint(0, 100), rng.randint(0, 100)) for _ in range(n)]
    return [[round(((rx - cx) ** 2 + (ry - cy) ** 2) ** 0.5) for cx, cy in rides]
            for rx, ry in robots]


def optimum(values):
    """Exact optimum of a square instance, by dynamic programming over subsets of tasks."""
    best = {0: 0}
    for row in values:
        nxt = {}
        for mask, v in best.items():
            for j, x in enumerate(row):
                if not mask >> j & 1 and nxt.get(mask | 1 << j, v + x - 1) < v + x:
                    nxt[mask | 1 << j] = v + x
        best = nxt
    return max(best.values())


def check_defaults(sim, tmp, n):
    values = ride_share(n, 1000 + n)
    ids = [f"p{i:02d}" for i in range(n)]
    fleet = os.path.join(tmp, "fleet")
    subprocess.run([sim, "pki", "--dir", fleet, "--ids", ",".join(ids)], check=True)
    inp = os.path.join(tmp, "values.json")
    json.dump({"values": values}, open(inp, "w"))
    ports = free_ports(n)
    started = time.monotonic()
    procs = []
    for i, pid in enumerate(ids):
        peers = ",".join(f"{q}={ports[j]}" for j, q in enumerate(ids) if j != i)
        procs.append(subprocess.Popen(
            [sim, "party", "--fleet-dir", fleet, "--id", pid, "--listen-port", str(ports[i]),
             "--peers", peers, "--input", inp, "--json"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    outs, usage = [], []
    for p in procs:  # bounded: the default ceiling is an hour; ctest's timeout is shorter
        out = p.stdout.read()
        p.stderr.read()
        _, status, ru = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
        usage.append(ru)
        try:
            outs.append(json.loads(out))
        except json.JSONDecodeError:
            outs.append({"status": f"exit {p.returncode}"})
    wall = time.monotonic() - started
    statuses = [o.get("status") for o in outs]
    if any(s != "ok" for s in statuses):
        print("not every party finished:", statuses, [o.get("abort") for o in outs])
        return 1
    tasks = [o["task"] for o in outs]
    if sorted(tasks) != list(range(n)):
        print("not one distinct task per robot")
        return 1
    if sum(values[i][tasks[i]] for i in range(n)) != optimum(values):
        print("the assignment is not an optimum")
        return 1
    cpu = [u.ru_utime + u.ru_stime for u in usage]
    rss = [u.ru_maxrss / 1024 for u in usage]
    print(f"{n} party processes, {n}x{n} ride-share, defaults: wall {wall:.1f} s, "
          f"{outs[0]['iterations']} iterations, {outs[0]['rounds']} rounds; per process CPU "
          f"{min(cpu):.1f}..{max(cpu):.1f} s, peak RSS {min(rss):.0f}..{max(rss):.0f} MB")
    return 0


def main():
    sim = sys.argv[1]
    mode = sys.argv[2] if len(sys.argv) > 2 else "kill"
    tmp = tempfile.mkdtemp(prefix="privauction-kill-")
    try:
        # Positive control: no kill, every party finishes with its own task.
        outs = collect(start_fleet(sim, tmp, 0), timeout=60)
        if any(o.get("status") != "ok" for o in outs):
            print("control run failed:", [o.get("status") for o in outs], [o.get("abort") or o.get("error") for o in outs])
            return 1
        tasks = [o["task"] for o in outs[:ROBOTS]]
        if sorted(tasks) != [0, 1, 2] or any(o["task"] is not None for o in outs[ROBOTS:]):
            print("control run: not one task per robot")
            return 1
        shutil.rmtree(os.path.join(tmp, "fleet"))

        if mode == "defaults":
            return check_defaults(sim, tmp, int(sys.argv[3]))
        if mode == "stall":
            return check_stall(sim, tmp)
        return check_signal(sim, tmp, signal.SIGKILL if mode == "kill" else signal.SIGSTOP)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
