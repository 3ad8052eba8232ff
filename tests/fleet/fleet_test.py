#!/usr/bin/env python3
"""Real privauctiond processes on loopback, driven through privauctionctl and the raw socket.

usage: fleet_test.py PRIVAUCTIOND PRIVAUCTIONCTL SCENARIO [ARGS...]

Scenarios (each one ctest test, see CMakeLists.txt):
  solve ROBOTS HELPERS TASKS  every robot's own result; together an exact optimum (brute force
                              over all assignments, independent of the daemon)
  waiting                     a robot that never submits keeps the auction waiting; every
                              daemon's status names it
  kill                        a daemon killed mid-auction: the others run it again among
                              themselves and every other robot reads its optimal result (over
                              the survivors' rows); after it restarts the next auction succeeds
  stop                        a daemon stopped (SIGSTOP) mid-auction: status and the journal
                              say the others wait for it; at dead-after they run it again
                              without it; after SIGCONT it reads `missed` for that auction and
                              the next auction succeeds
  committee_lost WHO          a committee client killed after dealing its row: the others get
                              optimal tasks; a member killed: every survivor aborts naming it
  unprovisioned               certificates not provisioned (a fresh install) or a broken config:
                              --check and a start exit 78, naming what is missing
  api                         malformed, oversized, out-of-order and 10^5 fuzzed requests get
                              errors, change nothing, and the daemon keeps serving
  group                       a process outside the socket's group cannot connect; one inside can
  notify                      READY=1 only once the API socket accepts; STATUS= and WATCHDOG=1
  secrets                     no submitted value appears in any log line of a whole fleet run
  range                       a per-auction value range (submit --value-bits 9): 3 daemons run a
                              ride-share auction in it, optimally, cheaper than in the fleet's 16
                              bits; a robot that gives another range is refused naming the
                              mismatch, a value outside the range is refused naming the range
  hostile MODE HOSTILE FRAMES STREAMS
                              an authenticated peer turned hostile (HOSTILE: privauction-hostile,
                              holding a real peer's key; MODE robots or committee, where it is a
                              committee client): the abort naming culprit 0x7fffffff, FRAMES
                              flood frames per target, STREAMS random frame streams per target;
                              no daemon exits, each one's peak RSS stays within the documented
                              bound, the auction it attacked aborts naming it, and an honest
                              auction right after is optimal

Every wait is bounded; every daemon is stopped (SIGTERM, then SIGKILL) on the way out. Valuations
are test data generated here; they are never printed.
"""
import json
import os
import random
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

from hungarian import hungarian_max  # this directory: an exact solver sharing no code with ours

DAEMON, CTL = sys.argv[1], sys.argv[2]


class Fail(Exception):
    pass


class Skip(Exception):
    """The scenario cannot run here (e.g. it needs root): exit SKIP_EXIT, not a pass."""


SKIP_EXIT = 77


def check(cond, msg):
    if not cond:
        raise Fail(msg)


def free_base_port(count):
    """A base port P such that P..P+count are free on 127.0.0.1 (probed, bounded tries), below
    the kernel's ephemeral range (32768 and up by default): a port in it can be taken as the
    source port of another daemon's outgoing connection before its own daemon listens."""
    rng = random.Random(os.getpid() ^ int(time.time()))
    try:
        low = int(open("/proc/sys/net/ipv4/ip_local_port_range").read().split()[0])
    except (OSError, ValueError, IndexError):
        low = 32768
    top = max(10000 + count + 2, min(low, 32768))
    for _ in range(200):
        base = rng.randrange(10000, top - count - 1)
        socks = []
        try:
            for k in range(count + 1):
                s = socket.socket()
                s.bind(("127.0.0.1", base + k))
                socks.append(s)
            return base
        except OSError:
            continue
        finally:
            for s in socks:
                s.close()
    raise Fail("no free port range found")


def ctl(*args, timeout=60):
    return subprocess.run([CTL, *args], capture_output=True, text=True, timeout=timeout)


def ctl_json(sock, *args, timeout=60):
    r = ctl(*args, "--socket", sock, "--json", timeout=timeout)
    try:
        return r.returncode, json.loads(r.stdout)
    except json.JSONDecodeError:
        raise Fail(f"privauctionctl {args[0]} printed no JSON (exit {r.returncode}): "
                   f"{r.stderr.strip()[:300]}")


def request(sock_path, obj_or_line, timeout=10):
    """One raw request line on a fresh connection; returns the decoded response."""
    line = obj_or_line if isinstance(obj_or_line, (bytes, str)) else json.dumps(obj_or_line)
    if isinstance(line, str):
        line = line.encode()
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        s.settimeout(timeout)
        s.connect(sock_path)
        s.sendall(line + b"\n")
        return json.loads(read_line(s))


def read_line(s):
    buf = b""
    while not buf.endswith(b"\n"):
        chunk = s.recv(65536)
        if not chunk:
            raise Fail("connection closed before a response line")
        buf += chunk
    return buf


class Fleet:
    def __init__(self, tmp, robots, helpers, extra_auction=None, log_level="info",
                 timeouts=None, committee=0):
        self.dir = os.path.join(tmp, "fleet")
        base = free_base_port(robots + helpers)
        extra = ["--committee", str(committee)] if committee else []
        r = ctl("fleet-init", "--dir", self.dir, "--robots", str(robots), "--helpers",
                str(helpers), "--base-port", str(base), *extra)
        check(r.returncode == 0, f"fleet-init failed: {r.stderr.strip()}")
        self.peers = []  # (id, config, socket)
        for line in r.stdout.strip().splitlines():
            pid, cfg, sock = line.split()
            self.peers.append((pid, cfg, sock))
        check(len(self.peers) == robots + helpers, "fleet-init printed one line per peer")
        for _, cfg, _ in self.peers:
            edit_config(cfg, extra_auction or {}, log_level, timeouts)
        self.procs = {}
        self.logs = {}
        self.rusage = {}

    def robots(self):
        return [p for p in self.peers if p[0].startswith("robot-")]

    def start(self, pid, env=None, daemon=None):
        _, cfg, sock = self.peer(pid)
        log = open(os.path.join(self.dir, pid + ".log"), "ab")
        self.logs[pid] = log.name
        self.procs[pid] = subprocess.Popen([daemon or DAEMON, "--config", cfg], stdout=log,
                                           stderr=subprocess.STDOUT, env=env)

    def start_all(self):
        for pid, _, _ in self.peers:
            self.start(pid)
        for pid, _, sock in self.peers:
            wait_for(lambda: ctl("status", "--socket", sock).returncode == 0, 30,
                     f"{pid}'s API socket never answered")

    def peer(self, pid):
        return next(p for p in self.peers if p[0] == pid)

    def kill(self, pid, sig=signal.SIGKILL):
        p = self.procs.pop(pid)
        p.send_signal(sig)
        p.wait(timeout=30)

    def stop_all(self):
        """SIGTERM to every daemon; each must exit 0 within 20 s. Keeps each one's resource
        usage (CPU time, peak RSS) in self.rusage."""
        for pid, p in list(self.procs.items()):
            p.send_signal(signal.SIGTERM)
        for pid, p in list(self.procs.items()):
            until = time.monotonic() + 20
            while True:
                done, status, usage = os.wait4(p.pid, os.WNOHANG)
                if done:
                    p.returncode = os.waitstatus_to_exitcode(status)
                    self.rusage[pid] = usage
                    break
                if time.monotonic() > until:
                    p.kill()
                    p.wait()
                    raise Fail(f"{pid} did not stop within 20 s of SIGTERM")
                time.sleep(0.05)
            check(p.returncode == 0, f"{pid} exited {p.returncode} on SIGTERM")
        self.procs.clear()

    def cleanup(self):
        for p in self.procs.values():
            p.kill()
            p.wait()
        self.procs.clear()


def edit_config(path, auction, log_level, timeouts=None):
    """Sets keys of [auction], [log] and [timeouts] in a fleet-init config (TOML written by
    privauctionctl). Failure detection keeps its defaults unless `timeouts` says otherwise."""
    text = open(path).read()
    for key, value in auction.items():
        text = set_key(text, "auction", key, value)
    text = set_key(text, "log", "level", json.dumps(log_level))
    for key, value in (timeouts or {}).items():
        text = set_key(text, "timeouts", key, value)
    open(path, "w").write(text)


def set_key(text, section, key, value):
    lines = text.splitlines()
    start = next((i for i, l in enumerate(lines) if l.strip() == f"[{section}]"), None)
    if start is None:
        lines += ["", f"[{section}]", f"{key} = {value}"]
        return "\n".join(lines) + "\n"
    end = next((i for i in range(start + 1, len(lines)) if lines[i].lstrip().startswith("[")),
               len(lines))
    for i in range(start + 1, end):
        if re.match(rf"\s*#?\s*{re.escape(key)}\s*=", lines[i]):
            lines[i] = f"{key} = {value}"
            return "\n".join(lines) + "\n"
    lines.insert(end, f"{key} = {value}")
    return "\n".join(lines) + "\n"


def wait_for(pred, seconds, msg):
    until = time.monotonic() + seconds
    while time.monotonic() < until:
        if pred():
            return
        time.sleep(0.1)
    raise Fail(msg)


def wait_all_linked(fleet, seconds=60):
    """Waits until every running daemon's status shows every link it keeps up (after a restart
    the peers' dial back-off can take seconds: an auction submitted before would run without
    the restarted robot after the gathering window, and it would read `missed`)."""
    def linked():
        for pid, _, sock in fleet.peers:
            if pid not in fleet.procs:
                continue
            r = ctl("status", "--socket", sock, "--json")
            if r.returncode != 0:
                return False
            st = json.loads(r.stdout)
            if any(p["link"] == "down" and p["id"] in fleet.procs for p in st["peers"]):
                return False
        return True
    wait_for(linked, seconds, "the daemons did not all link up again")


def wait_running(sock, auction):
    """Waits (at most 30 s) until the daemon at `sock` says `auction` is running past its set-up
    (during set-up a peer can still decline the session and send it back to waiting)."""
    def running():
        _, st = ctl_json(sock, "status")
        r = st.get("running") or {}
        return r.get("id") == auction and r.get("stage") == "auction"
    wait_for(running, 30, f"auction {auction} never started")


def ride_share(n, m, seed):
    rng = random.Random(seed)
    robots = [(rng.randint(0, 100), rng.randint(0, 100)) for _ in range(n)]
    rides = [(rng.randint(0, 100), rng.randint(0, 100)) for _ in range(m)]
    return [[round(((rx - cx) ** 2 + (ry - cy) ** 2) ** 0.5) for cx, cy in rides]
            for rx, ry in robots]


def optimum(values):
    """Exact optimum by dynamic programming over subsets (robots to distinct tasks, or none when
    n > m): best[mask] is the best total of giving the first popcount(mask) rows of the smaller
    side one distinct column each from `mask`. Independent of the daemon's algorithms."""
    n, m = len(values), len(values[0])
    rows = values if n <= m else [[values[i][j] for i in range(n)] for j in range(m)]
    r, c = len(rows), len(rows[0])
    best = {0: 0}
    for i in range(r):
        nxt = {}
        for mask, v in best.items():
            for j in range(c):
                if not mask >> j & 1:
                    k, s = mask | 1 << j, v + rows[i][j]
                    if nxt.get(k, s - 1) < s:
                        nxt[k] = s
        best = nxt
    return max(best.values())


def submit_all(fleet, auction, values, names=None, value_bits=None):
    for (pid, _, sock), row in zip(fleet.robots(), values):
        args = ["submit", "--socket", sock, "--auction", auction,
                "--values", ",".join(map(str, row))]
        if names:
            args += ["--tasks", ",".join(names)]
        if value_bits:
            args += ["--value-bits", str(value_bits)]
        r = ctl(*args)
        check(r.returncode == 0, f"{pid}: submit failed: {r.stderr.strip()}")


def results(fleet, auction, wait=180):
    out = {}
    for pid, _, sock in fleet.robots():
        rc, d = ctl_json(sock, "result", "--auction", auction, "--wait", str(wait),
                         timeout=wait + 30)
        out[pid] = (rc, d)
    return out


def check_optimal(values, res, exact=None):
    """`exact(values)` is the optimum's value; by default the subset dynamic programme below
    (exponential in the smaller side: scripts pass hungarian.hungarian_max for big shapes)."""
    n, m = len(values), len(values[0])
    taken, total = set(), 0
    for i, (pid, (rc, d)) in enumerate(sorted(res.items())):
        check(set(d) >= {"auction", "state", "task"}, f"{pid}: result fields {sorted(d)}")
        if d["state"] == "assigned":
            check(rc == 0, f"{pid}: exit {rc} for assigned")
            t = d["task"]
            check(isinstance(t, int) and 0 <= t < m and t not in taken, f"{pid}: task {t}")
            taken.add(t)
            total += values[i][t]
        else:
            check(d["state"] == "unassigned" and d["task"] is None and rc == 0,
                  f"{pid}: state {d['state']} exit {rc}")
    check(len(taken) == min(n, m), f"{len(taken)} robots assigned, expected {min(n, m)}")
    check(total == (exact or optimum)(values), "the assignment is not an optimum")


# ---- scenarios --------------------------------------------------------------------------------

def check_aborted_naming(robots, auction, victim):
    """Every (name, _, socket) in `robots` ends `auction` aborted, with a reason naming `victim`."""
    for pid, _, sock in robots:
        rc, d = ctl_json(sock, "result", "--auction", auction, "--wait", "60", timeout=90)
        check(rc == 3 and d["state"] == "aborted", f"{pid}: exit {rc}, {d}")
        check(victim in d.get("reason", ""), f"{pid}: reason does not name {victim}: {d}")


def scenario_solve(tmp, robots, helpers, tasks):
    robots, helpers, tasks = int(robots), int(helpers), int(tasks)
    fleet = Fleet(tmp, robots, helpers)
    try:
        fleet.start_all()
        values = ride_share(robots, tasks, 100 * robots + tasks)
        t0 = time.monotonic()
        submit_all(fleet, "solve-1", values, [f"ride-{j}" for j in range(tasks)])
        res = results(fleet, "solve-1", wait=1200 if robots >= 8 else 180)
        wall = time.monotonic() - t0
        check_optimal(values, res)
        for pid, (rc, d) in res.items():
            if d["state"] == "assigned":
                check(d.get("task_name") == f"ride-{d['task']}", f"{pid}: task_name")
        # A helper holds no result; a robot's daemon answers only for itself.
        for pid, _, sock in fleet.peers:
            if pid.startswith("helper-"):
                rc, d = ctl_json(sock, "result", "--auction", "solve-1")
                check(rc == 1, f"{pid}: a helper has no result (exit {rc})")
        _, st = ctl_json(fleet.peers[0][2], "status")
        last = st.get("last_auction") or {}
        check(last.get("id") == "solve-1" and last.get("state") == "finished",
              f"status last_auction {last}")
        print(f"{robots} robots + {helpers} helpers, {tasks} tasks: submit to last result "
              f"{wall:.2f} s; {last.get('iterations')} iterations, {last.get('rounds')} rounds, "
              f"{last.get('bytes_sent', 0) / 1e6:.2f} MB sent by {fleet.peers[0][0]}")
        fleet.stop_all()
        cpu = [u.ru_utime + u.ru_stime for u in fleet.rusage.values()]
        rss = [u.ru_maxrss / 1024 for u in fleet.rusage.values()]
        print(f"per daemon: CPU {min(cpu):.1f}..{max(cpu):.1f} s, peak RSS "
              f"{min(rss):.0f}..{max(rss):.0f} MB")
    finally:
        fleet.cleanup()


def scenario_waiting(tmp):
    fleet = Fleet(tmp, 3, 0)
    try:
        fleet.start_all()
        values = ride_share(3, 3, 7)
        lazy = fleet.robots()[2][0]
        for (pid, _, sock), row in zip(fleet.robots()[:2], values):
            check(ctl("submit", "--socket", sock, "--auction", "w1", "--values",
                      ",".join(map(str, row))).returncode == 0, f"{pid}: submit")

        def everyone_names_lazy():
            for pid, _, sock in fleet.peers:
                _, st = ctl_json(sock, "status")
                waiting = {a["id"]: a["not_ready"] for a in st.get("waiting", [])}
                if waiting.get("w1") != [lazy]:
                    return False
            return True
        wait_for(everyone_names_lazy, 20, f"not every status names {lazy} as not ready")
        rc, d = ctl_json(fleet.robots()[0][2], "result", "--auction", "w1", "--wait", "1")
        check(rc == 4 and d["state"] == "pending", f"result while waiting: exit {rc}, {d}")
        # The lazy robot submits: the auction runs and finishes.
        sock = fleet.peer(lazy)[2]
        check(ctl("submit", "--socket", sock, "--auction", "w1", "--values",
                  ",".join(map(str, values[2]))).returncode == 0, "late submit")
        check_optimal(values, results(fleet, "w1"))
        fleet.stop_all()
    finally:
        fleet.cleanup()


def survivors_optimal(fleet, auction, values, victim, wait=180):
    """Every robot but `victim` reads a final optimal result of `auction` over the survivors'
    rows, run again among them (2 attempts); never aborted."""
    survivors = [r for r in fleet.robots() if r[0] != victim]
    rows = [row for (pid, _, _), row in zip(fleet.robots(), values) if pid != victim]
    res = {}
    for pid, _, sock in survivors:
        rc, d = ctl_json(sock, "result", "--auction", auction, "--wait", str(wait),
                         timeout=wait + 30)
        check(d.get("state") in ("assigned", "unassigned"), f"{pid}: {d}")
        check(d.get("attempts") == 2 and victim not in d.get("participants", [victim]),
              f"{pid}: attempts {d.get('attempts')}, participants {d.get('participants')}")
        res[pid] = (rc, d)
    check_optimal(rows, res)


def scenario_kill(tmp):
    # Fixed-iteration mode keeps the auction running long enough to kill a daemon inside it.
    fleet = Fleet(tmp, 3, 1, extra_auction={"fixed_iterations": "400"})
    try:
        fleet.start_all()
        values = ride_share(3, 3, 11)
        submit_all(fleet, "k1", values)
        first = fleet.robots()[0][2]
        wait_running(first, "k1")
        victim = fleet.robots()[2][0]
        t_kill = time.monotonic()
        fleet.kill(victim)
        survivors_optimal(fleet, "k1", values, victim)
        elapsed = time.monotonic() - t_kill
        print(f"k1 run again among the survivors: every survivor's optimal result {elapsed:.1f} s "
              "after the kill")
        logs = open(fleet.logs[fleet.robots()[0][0]], errors="replace").read()
        check(re.search(rf"auction k1: attempt 1: .*{victim}.*runs again among the survivors",
                        logs), "the journal does not say which attempt ended and whom it lost")
        fleet.start(victim)
        wait_for(lambda: ctl("status", "--socket", fleet.peer(victim)[2]).returncode == 0, 30,
                 "restarted daemon never answered")
        time.sleep(1)
        wait_all_linked(fleet)
        submit_all(fleet, "k2", values)
        check_optimal(values, results(fleet, "k2", wait=240))
        fleet.stop_all()
    finally:
        fleet.cleanup()


def scenario_kill_final(tmp):
    """Three robots, one SIGKILLed mid-auction: the two survivors cannot run it again (fewer than
    3 computing), so it ends aborted, with one reason text on both (from the agreed abort, not
    each daemon's own view), and last_auction's counters are how far it got (iterations and
    rounds, not 0) (issue 26)."""
    fleet = Fleet(tmp, 3, 0, extra_auction={"fixed_iterations": "400"})
    try:
        fleet.start_all()
        values = ride_share(3, 3, 13)
        submit_all(fleet, "f1", values)
        first = fleet.robots()[0][2]
        wait_running(first, "f1")
        wait_for(lambda: ((ctl_json(first, "status")[1].get("running") or {}).get("progress") or {})
                 .get("iterations", 0) >= 2, 60, "the running auction's progress never counted "
                 "2 iterations")
        _, st = ctl_json(first, "status")
        p = st["running"]["progress"]
        check(p["fixed_iterations"] == 400 and p["step"] > 0 and p["bytes_sent"] > 0 and
              p["rounds_per_iteration"] > 0 and p["bytes_per_iteration"] > 0 and
              p["elapsed_s"] >= 0, f"progress: {p}")
        text = ctl("status", "--socket", first).stdout
        check(re.search(r"running: f1 .*iteration \d+ of 400, step \d+, .* sent; per iteration "
                        r"\d+ rounds", text), f"privauctionctl status shows no progress:\n{text}")
        victim = fleet.robots()[2][0]
        fleet.kill(victim)
        reasons = {}
        for pid, _, sock in fleet.robots():
            if pid == victim:
                continue
            rc, d = ctl_json(sock, "result", "--auction", "f1", "--wait", "120", timeout=150)
            check(rc == 3 and d.get("state") == "aborted", f"{pid}: exit {rc}, {d}")
            reasons[pid] = d.get("reason", "")
            _, st = ctl_json(sock, "status")
            last = st.get("last_auction") or {}
            check(last.get("id") == "f1" and last.get("state") == "aborted" and
                  last.get("iterations", 0) >= 2 and last.get("rounds", 0) > 0 and
                  last.get("bytes_sent", 0) > 0, f"{pid}: last_auction counters: {last}")
        texts = set(reasons.values())
        check(len(texts) == 1, f"the survivors give different reasons: {reasons}")
        reason = texts.pop()
        check(victim in reason and "not run again" in reason and "(link:" not in reason,
              f"reason: {reason}")
        print(f"one reason on both survivors: {reason}; last_auction counted "
              f"{last['iterations']} iterations, {last['rounds']} rounds; status showed {p}")
        fleet.stop_all()
    finally:
        fleet.cleanup()


def scenario_watch(tmp):
    """watch (issue 26) on real daemons: a watcher per robot sees submitted, started and result
    in that order on one connection, the result the same as `result` answers; privauctionctl
    watch --auction on a final auction prints its result and exits 0; --for ends a quiet watch."""
    fleet = Fleet(tmp, 3, 0)
    try:
        fleet.start_all()
        watchers = {}
        for pid, _, sock in fleet.robots():
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            s.settimeout(60)
            s.connect(sock)
            s.sendall(b'{"op":"watch"}\n')
            f = s.makefile("rb")
            first = json.loads(f.readline())
            check(first.get("ok") is True and first.get("watching") is True, f"{pid}: {first}")
            watchers[pid] = (s, f)
        values = ride_share(3, 3, 21)
        submit_all(fleet, "w1", values)
        res = results(fleet, "w1", wait=120)
        check_optimal(values, res)
        for pid, _, sock in fleet.robots():
            s, f = watchers[pid]
            events = []
            while not events or events[-1].get("event") != "result":
                line = f.readline()
                check(line, f"{pid}: the watch ended before the result; got {events}")
                events.append(json.loads(line))
            kinds = [e["event"] for e in events]
            check(kinds == ["submitted", "started", "result"], f"{pid}: events {kinds}")
            check(all(e["auction"] == "w1" and e["ok"] is True and e["api"] == 1 for e in events),
                  f"{pid}: {events}")
            check(events[1]["attempt"] == 1 and len(events[1]["participants"]) == 3,
                  f"{pid}: started: {events[1]}")
            got = res[pid][1]
            check(events[2]["state"] == got["state"] and events[2]["task"] == got["task"],
                  f"{pid}: result event {events[2]}, result {got}")
            s.close()
        sock = fleet.robots()[0][2]
        r = ctl("watch", "--auction", "w1", "--socket", sock, timeout=30)
        check(r.returncode == 0 and r.stdout.startswith("auction w1: "),
              f"watch --auction of a final auction: exit {r.returncode}, {r.stdout!r} {r.stderr!r}")
        r = ctl("--socket", sock, "watch", "--for", "1", timeout=30)
        check(r.returncode == 0 and r.stdout == "", f"watch --for 1: exit {r.returncode}, {r.stdout!r}")
        r = ctl("watch", "--auction", "w9", "--for", "1", "--socket", sock, timeout=30)
        check(r.returncode == 4, f"watch --auction of a pending id --for 1: exit {r.returncode}")
        print("a watcher per robot saw submitted, started, result (the result's own); "
              "privauctionctl watch --auction and --for end as documented")
        fleet.stop_all()
    finally:
        fleet.cleanup()


ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def scenario_python_client(tmp):
    """The Python client (client/python/privauction) against real daemons: submit with
    ride_share_row, watch and result give every robot its optimal ride; the daemon's refusal of
    another API version comes back as privauction.UnsupportedApi; then the example robot
    program, examples/python/robot.py, on every robot at once (issue 26)."""
    sys.path.insert(0, os.path.join(ROOT, "client", "python"))
    import privauction
    fleet = Fleet(tmp, 3, 0)
    try:
        fleet.start_all()
        rng = random.Random(31)
        rides = [(rng.uniform(0, 100), rng.uniform(0, 100)) for _ in range(4)]
        robots = [(rng.uniform(0, 100), rng.uniform(0, 100)) for _ in range(3)]
        rows = [privauction.ride_share_row(p, rides, 10, 150.0) for p in robots]
        watcher = privauction.Client(fleet.robots()[0][2], timeout=30)
        events = watcher.watch("p1", timeout=120)  # registered before the submits
        for (pid, _, sock), row in zip(fleet.robots(), rows):
            with privauction.Client(sock) as c:
                c.submit("p1", row, tasks=[f"ride-{i}" for i in range(4)], value_bits=10)
        got = {}
        for pid, _, sock in fleet.robots():
            with privauction.Client(sock) as c:
                r = c.result("p1", wait=120)
            check(r.state in ("assigned", "unassigned"), f"{pid}: {r}")
            got[pid] = (0, {"state": r.state, "task": r.task, "auction": "p1"})
        check_optimal(rows, got)
        rest = [e.kind for e in events]
        check(rest == ["submitted", "started", "result"], f"watch events: {rest}")
        watcher.close()
        with privauction.Client(fleet.robots()[0][2]) as c:
            try:
                c._call({"op": "status", "api": 2})
                raise Fail("a request for API 2 was answered")
            except privauction.UnsupportedApi as e:
                check(e.code == "unsupported_api", f"{e}")
            try:
                c.result("never-submitted")
                raise Fail("result of an unknown auction was answered")
            except privauction.UnknownAuction:
                pass
        # The example program, on every robot at once.
        example = os.path.join(ROOT, "examples", "python", "robot.py")
        env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "client", "python"))
        spec = ":".join(f"{x:.1f},{y:.1f}" for x, y in rides)
        procs = [subprocess.Popen([sys.executable, example, "--auction", "p2", "--position",
                                   f"{p[0]:.1f},{p[1]:.1f}", "--rides", spec, "--socket", sock,
                                   "--wait", "120"], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True, env=env)
                 for p, (_, _, sock) in zip(robots, fleet.robots())]
        outs = [p.communicate(timeout=180) for p in procs]
        for p, (out, err) in zip(procs, outs):
            check(p.returncode == 0 and (out.startswith("ride ") or out.startswith("no ride")),
                  f"robot.py: exit {p.returncode}, {out!r} {err!r}")
        # Its rows: ride_share_row at its defaults (12 bits, 150), of the rides as it parsed them.
        parsed = [tuple(float(v) for v in p.split(",")) for p in spec.split(":")]
        rows2 = [privauction.ride_share_row((float(f"{p[0]:.1f}"), float(f"{p[1]:.1f}")), parsed,
                                            12, 150.0) for p in robots]
        res2 = {}
        for (pid, _, _), (out, _) in zip(fleet.robots(), outs):
            task = int(out.split()[1]) if out.startswith("ride ") else None
            res2[pid] = (0, {"state": "assigned" if task is not None else "unassigned",
                             "task": task, "auction": "p2"})
        check_optimal(rows2, res2)
        print(f"python client: optimal rides for 3 robots, watch {rest}, "
              f"UnsupportedApi for API 2; examples/python/robot.py: {[o.strip() for o, _ in outs]}")
        fleet.stop_all()
    finally:
        fleet.cleanup()


def scenario_cpp_client(tmp):
    """The C++ client's example robot program (examples/cpp/robot.cc, on libprivauction-client)
    on every robot of a real fleet at once: every robot's ride is the optimum over the rows
    that the Python module computes for the same positions (the two valuation helpers agree);
    it exits 1 naming the socket when no daemon listens (issue 26)."""
    sys.path.insert(0, os.path.join(ROOT, "client", "python"))
    import privauction
    example = os.environ.get("PRIVAUCTION_EXAMPLE_ROBOT", "")
    check(os.access(example, os.X_OK), f"no example robot program at {example!r}")
    fleet = Fleet(tmp, 3, 0)
    try:
        fleet.start_all()
        rng = random.Random(41)
        rides = [(round(rng.uniform(0, 100), 1), round(rng.uniform(0, 100), 1)) for _ in range(5)]
        robots = [(round(rng.uniform(0, 100), 1), round(rng.uniform(0, 100), 1)) for _ in range(3)]
        spec = ":".join(f"{x},{y}" for x, y in rides)
        procs = [subprocess.Popen([example, "--auction", "c1", "--position", f"{p[0]},{p[1]}",
                                   "--rides", spec, "--socket", sock, "--wait", "120"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for p, (_, _, sock) in zip(robots, fleet.robots())]
        outs = [p.communicate(timeout=180) for p in procs]
        res = {}
        for p, (pid, _, _), (out, err) in zip(procs, fleet.robots(), outs):
            check(p.returncode == 0 and (out.startswith("ride ") or out.startswith("no ride")),
                  f"{pid}: robot: exit {p.returncode}, {out!r} {err!r}")
            task = int(out.split()[1]) if out.startswith("ride ") else None
            res[pid] = (0, {"state": "assigned" if task is not None else "unassigned",
                            "task": task, "auction": "c1"})
        rows = [privauction.ride_share_row(p, rides, 12, 150.0) for p in robots]
        check_optimal(rows, res)
        r = subprocess.run([example, "--auction", "c2", "--position", "1,1", "--rides", "2,2",
                            "--socket", os.path.join(tmp, "nothing.sock")],
                           capture_output=True, text=True, timeout=30)
        check(r.returncode == 1 and "cannot connect to" in r.stderr, f"no daemon: {r.returncode} "
              f"{r.stderr!r}")
        print(f"examples/cpp/robot (libprivauction-client): {[o.strip() for o, _ in outs]}, the "
              "optimum over the Python helper's rows; exit 1 without a daemon")
        fleet.stop_all()
    finally:
        fleet.cleanup()


def scenario_stop(tmp):
    """SIGSTOP of a daemon mid-auction (TCP stays open, nothing is sent): while the others wait,
    status and the journal say for whom; at dead-after they run it again without it, optimally;
    after SIGCONT it reads `missed` for that auction and the next auction succeeds."""
    dead_after = 15
    # progress_ms stays at its default (300 s): the continued daemon's wait in s1 must end
    # because its peers send their aborts of s1 again when its links come back (the first ones
    # were lost with the links), not at that bound, long after s2's set-up gave up (30 s).
    fleet = Fleet(tmp, 3, 1, extra_auction={"fixed_iterations": "400"},
                  timeouts={"dead_after_ms": str(dead_after * 1000)})
    try:
        fleet.start_all()
        values = ride_share(3, 3, 12)
        submit_all(fleet, "s1", values)
        first = fleet.robots()[0][2]
        wait_running(first, "s1")
        victim = fleet.robots()[2][0]
        t_stop = time.monotonic()
        fleet.procs[victim].send_signal(signal.SIGSTOP)

        # Which survivor waits on the victim itself depends on the step: robot-01 may wait for
        # robot-02, which waits for the victim. Some survivor must name it.
        survivors = [sock for name, _, sock in fleet.peers if name != victim]
        waiter = []

        def waits_for_victim():
            for sock in survivors:
                _, st = ctl_json(sock, "status")
                w = (st.get("running") or {}).get("waiting_for") or {}
                if w.get("peer") == victim and w.get("peer_alive") is True and w["for_s"] >= 2:
                    waiter[:] = [sock]
                    return True
            return False
        wait_for(waits_for_victim, 10, f"no survivor's status said it waits for {victim}")
        text = ctl("status", "--socket", waiter[0]).stdout
        check(f"waiting for {victim} for " in text and "(alive" in text,
              f"privauctionctl status does not say whom it waits for:\n{text}")
        survivors_optimal(fleet, "s1", values, victim, wait=120)
        elapsed = time.monotonic() - t_stop
        check(0.8 * dead_after <= elapsed <= dead_after + 15,
              f"the results came {elapsed:.1f} s after SIGSTOP; dead-after is {dead_after} s")
        logs = "".join(open(fleet.logs[name], errors="replace").read()
                       for name, _, _ in fleet.peers if name != victim)
        check(re.search(rf"auction s1: step \d+: waiting for {victim} for 1\d s \(alive", logs),
              "the journal has no line saying whom the auction waits for")
        print(f"every survivor's result of the retry {elapsed:.1f} s after SIGSTOP "
              f"(dead_after_ms = {dead_after * 1000})")
        fleet.procs[victim].send_signal(signal.SIGCONT)
        wait_for(lambda: ctl("status", "--socket", fleet.peer(victim)[2]).returncode == 0, 30,
                 "the continued daemon never answered")
        t_cont = time.monotonic()
        rc, d = ctl_json(fleet.peer(victim)[2], "result", "--auction", "s1", "--wait", "30",
                         timeout=60)
        took = time.monotonic() - t_cont
        check(rc == 5 and d["state"] == "missed" and "started without this robot" in d["reason"],
              f"{victim}: s1 after SIGCONT: exit {rc}, {d}")
        check(took < 20, f"{victim} ended s1 {took:.1f} s after SIGCONT (its peers' aborts "
                         "should reach it when its links come back)")
        print(f"{victim} ended s1 as missed {took:.1f} s after SIGCONT")
        wait_all_linked(fleet)
        submit_all(fleet, "s2", values)
        check_optimal(values, results(fleet, "s2", wait=240))
        fleet.stop_all()
    finally:
        fleet.cleanup()


def scenario_unprovisioned(tmp):
    """A fresh install: the packaged config names certificates that do not exist yet. --check and
    a start both exit 78 (EX_CONFIG: the unit's RestartPreventExitStatus, so no restart loop),
    naming every missing file and what to provision; a config that does not parse is 78 too."""
    conf = os.path.join(tmp, "privauctiond.conf")
    shipped = open(os.path.join(os.path.dirname(__file__), "..", "..", "etc",
                                "privauctiond.conf")).read()
    missing = os.path.join(tmp, "nothing-here")
    text = shipped.replace("/etc/privauctiond/", missing + "/")
    text = set_key(text, "api", "socket", json.dumps(os.path.join(tmp, "api.sock")))
    open(conf, "w").write(text)
    for args in (["--check", "--config", conf], ["--config", conf]):
        r = subprocess.run([DAEMON] + args, capture_output=True, text=True, timeout=30)
        check(r.returncode == 78, f"privauctiond {' '.join(args)}: exit {r.returncode}, not 78")
        for what in ("tls.ca", "tls.certificate", "tls.key", "provision this peer's certificate"):
            check(what in r.stderr, f"privauctiond {' '.join(args)} does not name {what}:\n"
                                    f"{r.stderr}")
    check(not os.path.exists(os.path.join(tmp, "api.sock")), "an unprovisioned start made a socket")
    open(conf, "w").write("[peer\nid = 1\n")
    r = subprocess.run([DAEMON, "--check", "--config", conf], capture_output=True, text=True,
                       timeout=30)
    check(r.returncode == 78 and conf in r.stderr, f"a broken config: exit {r.returncode}, "
                                                   f"{r.stderr.strip()}")
    # Under systemd stderr is the journal (JOURNAL_STREAM names its device and inode): every
    # line carries its priority, "<3>" (err) for the problems, so that journalctl -p warning
    # shows them; the provisioning steps are "<5>" (notice).
    open(conf, "w").write(text)
    with open(os.path.join(tmp, "stderr.txt"), "w+") as err:
        st = os.fstat(err.fileno())
        env = dict(os.environ, JOURNAL_STREAM=f"{st.st_dev}:{st.st_ino}")
        r = subprocess.run([DAEMON, "--config", conf], stderr=err, stdout=subprocess.DEVNULL,
                           env=env, timeout=30)
        err.seek(0)
        lines = err.read().splitlines()
    check(r.returncode == 78, f"a start under the journal: exit {r.returncode}")
    check(lines and all(re.match(r"^<[35]>privauctiond: ", l) for l in lines),
          "a line without its priority prefix:\n" + "\n".join(lines))
    check(any(l.startswith("<3>") and "tls.key" in l for l in lines), "no err line names tls.key")
    check(any(l.startswith("<5>") and "cert request" in l for l in lines),
          "the provisioning steps are not at notice")
    print("unprovisioned and broken configurations exit 78, naming what is missing; under the "
          "journal each line has its priority (err for problems)")


def scenario_api(tmp):
    fleet = Fleet(tmp, 3, 0)
    try:
        fleet.start_all()
        sock = fleet.robots()[0][2]
        bad = [b"", b"not json", b"[1,2]", b"{}", b'{"op":"frobnicate"}', b'{"op":17}',
               b'{"op":"submit"}', b'{"op":"submit","auction":"a b","values":[1]}',
               b'{"op":"submit","auction":"x","values":"1,2"}',
               b'{"op":"submit","auction":"x","values":[1,2.5,3]}',
               b'{"op":"submit","auction":"x","values":[1,2,99999999999]}',
               b'{"op":"submit","auction":"x","values":[]}',
               b'{"op":"submit","auction":"x","values":[1,2],"tasks":["a"]}',
               b'{"op":"result","auction":"never-submitted"}',
               b'{"op":"withdraw","auction":"never-submitted"}',
               b'{"op":"result","auction":"x","wait":-1}', b"\xff\xfe{", b'{"op":"status"' ]
        for line in bad:
            d = request(sock, line)
            check(d.get("ok") is False and "code" in d.get("error", {}),
                  f"no error response to a bad request ({line[:40]!r}): {d}")
        d = request(sock, b'{"op":"submit","auction":"big","values":[' + b"1," * 40000 + b"1]}")
        check(d.get("error", {}).get("code") == "too_large", f"oversized: {d}")
        # Out of order: a second submit, a withdraw, then a result that still says pending.
        ok = request(sock, {"op": "submit", "auction": "o1", "values": [1, 2, 3]})
        check(ok.get("ok") is True, f"submit: {ok}")
        d = request(sock, {"op": "submit", "auction": "o1", "values": [1, 2, 3]})
        check(d["error"]["code"] == "already_submitted", f"second submit: {d}")
        d = request(sock, {"op": "result", "auction": "o1"})
        check(d.get("state") == "pending", f"result: {d}")
        # 10^5 fuzzed lines, pipelined on a few connections; one response line each.
        rng = random.Random(5)
        seeds = [l for l in bad if l] + [b'{"op":"submit","auction":"f1","values":[1,2,3]}',
                                         b'{"op":"status"}', b'{"op":"result","auction":"o1"}']
        sent = answered = 0
        for _ in range(10):
            with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
                s.settimeout(60)
                s.connect(sock)
                batch = []
                for _ in range(10000):
                    line = bytearray(rng.choice(seeds))
                    for _ in range(rng.randint(0, 4)):
                        if line and rng.random() < 0.7:
                            line[rng.randrange(len(line))] = rng.randrange(256)
                        else:
                            line.insert(rng.randrange(len(line) + 1), rng.randrange(256))
                    batch.append(bytes(line).replace(b"\n", b" "))
                payload = b"\n".join(batch) + b"\n"
                # Send and read at once: the daemon answers in order and stops reading while
                # its answers are not read.
                writer = threading.Thread(target=s.sendall, args=(payload,))
                writer.start()
                sent += len(batch)
                buf = b""
                while buf.count(b"\n") < len(batch):
                    chunk = s.recv(1 << 20)
                    if not chunk:
                        break
                    buf += chunk
                writer.join(timeout=60)
                answered += buf.count(b"\n")
        check(answered == sent, f"{sent} fuzzed requests, {answered} responses")
        check(fleet.procs[fleet.robots()[0][0]].poll() is None, "the daemon died")
        d = request(sock, {"op": "status"})
        check(d.get("ok") is True, "status after fuzzing")
        # Nothing changed: o1 is still pending with this robot's row and can still run.
        d = request(sock, {"op": "withdraw", "auction": "o1"})
        check(d.get("ok") is True, f"withdraw o1: {d}")
        values = ride_share(3, 3, 3)
        submit_all(fleet, "after-fuzz", values)
        check_optimal(values, results(fleet, "after-fuzz"))
        fleet.stop_all()
    finally:
        fleet.cleanup()


def scenario_group(tmp):
    if os.geteuid() != 0:
        raise Skip("needs root to drop privileges")
    import grp
    fleet = Fleet(tmp, 3, 0)
    try:
        group = grp.getgrnam("nogroup")
        for _, cfg, _ in fleet.peers:
            text = set_key(open(cfg).read(), "api", "group", json.dumps(group.gr_name))
            open(cfg, "w").write(set_key(text, "api", "mode", '"0660"'))
        os.chmod(tmp, 0o755)
        os.chmod(fleet.dir, 0o755)
        for root, dirs, _ in os.walk(fleet.dir):
            for d in dirs:
                os.chmod(os.path.join(root, d), 0o755)
        fleet.start_all()
        sock = fleet.robots()[0][2]
        st = os.stat(sock)
        check(st.st_mode & 0o777 == 0o660, f"socket mode {oct(st.st_mode & 0o777)}")
        check(st.st_gid == group.gr_gid, "socket group")

        def try_as(uid, gid):
            pid = os.fork()
            if pid == 0:
                try:
                    os.setgroups([])
                    os.setgid(gid)
                    os.setuid(uid)
                    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
                    s.connect(sock)
                    os._exit(0)
                except PermissionError:
                    os._exit(13)
                except Exception:
                    os._exit(1)
            return os.waitpid(pid, 0)[1] >> 8
        check(try_as(65534, 65533 if group.gr_gid != 65533 else 65532) == 13,
              "a user outside the group connected")
        check(try_as(65534, group.gr_gid) == 0, "a user in the group could not connect")
        fleet.stop_all()
    finally:
        fleet.cleanup()


def scenario_notify(tmp):
    fleet = Fleet(tmp, 3, 0)
    try:
        note = os.path.join(tmp, "notify.sock")
        ns = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        ns.bind(note)
        ns.settimeout(1)
        for pid, _, _ in fleet.peers[1:]:
            fleet.start(pid)
        pid0, _, sock0 = fleet.peers[0]
        env = dict(os.environ, NOTIFY_SOCKET=note, WATCHDOG_USEC="1000000")
        fleet.start(pid0, env=env)
        env_pid = fleet.procs[pid0].pid
        seen, ready_checked = [], False
        until = time.monotonic() + 30
        while time.monotonic() < until and not (ready_checked and any(
                m.startswith("WATCHDOG=1") for m in seen) and any(
                "STATUS=" in m and "linked" in m for m in seen)):
            try:
                msg = ns.recv(4096).decode()
            except socket.timeout:
                continue
            seen.append(msg)
            if "READY=1" in msg and not ready_checked:
                with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
                    s.connect(sock0)  # must accept at once: READY=1 means the API is up
                ready_checked = True
        check(ready_checked, f"no READY=1 from pid {env_pid}: {seen[:5]}")
        check(any("WATCHDOG=1" in m for m in seen), "no WATCHDOG=1")
        check(any("STATUS=" in m for m in seen), "no STATUS=")
        fleet.kill(pid0, signal.SIGTERM)
        stopping = False
        try:
            while True:
                if "STOPPING=1" in ns.recv(4096).decode():
                    stopping = True
        except socket.timeout:
            pass
        check(stopping, "no STOPPING=1 on SIGTERM")
        fleet.stop_all()
    finally:
        fleet.cleanup()


def scenario_secrets(tmp):
    fleet = Fleet(tmp, 3, 1, log_level="trace")
    try:
        fleet.start_all()
        rng = random.Random(99)
        # Distinctive values (five digits) so that a leak cannot hide among ports and counts.
        values = [[rng.randint(10000, 32000) for _ in range(3)] for _ in range(3)]
        submit_all(fleet, "s1", values)
        check_optimal(values, results(fleet, "s1"))
        fleet.stop_all()
        pattern = re.compile(r"(?<!\d)(" + "|".join(str(v) for row in values for v in row) +
                             r")(?!\d)")
        lines = 0
        for pid, path in fleet.logs.items():
            for line in open(path, errors="replace"):
                lines += 1
                check(not pattern.search(line), f"a submitted value in {pid}'s log")
        check(lines > 10, f"only {lines} log lines: is anything logged?")
        print(f"{lines} log lines of 4 daemons at trace level: no submitted value")
    finally:
        fleet.cleanup()


def scenario_range(tmp):
    """Issue 24: the value range per auction, public metadata the robots agree on."""
    fleet = Fleet(tmp, 3, 0)
    try:
        fleet.start_all()
        (r1, _, s1), (r2, _, s2), (r3, _, s3) = fleet.robots()
        values = ride_share(3, 8, 24)  # distances on a 100 x 100 grid: 0..141, 9 bits
        check(max(max(row) for row in values) < 256, "ride-share values fit 9 bits")
        # A value outside the auction's range: out_of_range naming the range, not the value.
        r = ctl("submit", "--socket", s3, "--auction", "x1", "--values", "3,300,7",
                "--value-bits", "9")
        check(r.returncode == 1 and "out_of_range" in r.stderr and
              "value 2 of 3 is outside [-256, 256) (value_bits 9)" in r.stderr and
              "300" not in r.stderr, f"out of range: exit {r.returncode} {r.stderr.strip()!r}")
        r = ctl("submit", "--socket", s3, "--auction", "x1", "--values", "3", "--value-bits", "17")
        check(r.returncode == 1 and "value_bits 17 is outside 2..16" in r.stderr,
              f"above the fleet's range: exit {r.returncode} {r.stderr.strip()!r}")
        # Mismatch: robot-01 submits with 9 bits; once the others know, another range (or none:
        # derived, the fleet's default) is refused naming robot-01 and both ranges.
        row = ",".join(map(str, values[0]))
        r = ctl("submit", "--socket", s1, "--auction", "m1", "--values", row, "--value-bits", "9")
        check(r.returncode == 0, f"{r1}: submit: {r.stderr.strip()}")

        def announced():
            _, st = ctl_json(s2, "status")
            return any(a["id"] == "m1" and a.get("value_bits") == 9 for a in st["waiting"])
        wait_for(announced, 20, f"{r2}'s status never showed m1 with value_bits 9")
        for extra, theirs in ((["--value-bits", "10"], 10), ([], "derived")):
            r = ctl("submit", "--socket", s2, "--auction", "m1", "--values",
                    ",".join(map(str, values[1])), *extra)
            want = f"{r1} announced value_bits 9 for auction m1, this submit {theirs}"
            check(r.returncode == 1 and "value_bits_mismatch" in r.stderr and want in r.stderr,
                  f"mismatch {theirs}: exit {r.returncode} {r.stderr.strip()!r}")
        r = ctl("status", "--socket", s3)
        check("m1 (8 tasks, value_bits 9), not ready: robot-02, robot-03" in r.stdout,
              f"{r3}'s status: {r.stdout!r}")
        check(ctl("withdraw", "--socket", s1, "--auction", "m1").returncode == 0, "withdraw m1")
        # The same auction in the fleet's range, derived (no value_bits), then in 9 bits: all
        # optimal; 9 bits is cheaper than 16; the derived range is the least that holds every
        # value (the plain rule, computed here from all rows).
        flat = [v for row in values for v in row]
        derived = next(b for b in range(2, 17)
                       if max(flat) < 2 ** (b - 1) and -min(flat) <= 2 ** (b - 1))
        figures = {}
        for bits, auction in ((16, "wide-1"), (None, "derived-1"), (9, "ride-1")):
            t0 = time.monotonic()
            submit_all(fleet, auction, values, value_bits=bits)
            check_optimal(values, results(fleet, auction))
            wall = time.monotonic() - t0
            sent = 0
            for pid, _, sock in fleet.peers:
                _, st = ctl_json(sock, "status")
                last = st.get("last_auction") or {}
                check(last.get("id") == auction and last.get("state") == "finished",
                      f"{pid}: last auction {last}")
                sent += last["bytes_sent"]
            check(last.get("value_bits") == (bits or derived),
                  f"{auction} ran at value_bits {last.get('value_bits')}")
            figures[bits or "derived"] = (last["iterations"], last["rounds"], sent, wall)
            print(f"value_bits {bits or 'derived'}: 3x8 ride-share optimal; {last['iterations']} "
                  f"iterations, {last['rounds']} rounds, {sent / 1e6:.2f} MB sent by all, "
                  f"{wall:.1f} s submit to last result")
        # Cheaper on the fleet's link (the Wi-Fi model the cost model minimises: the variants
        # it picks for the narrower range may trade bytes for rounds): rounds * 2 ms + bytes at
        # 50 Mbit/s.
        def modelled(f):
            return f[1] * 0.002 + f[2] * 8 / 50e6
        check(modelled(figures[9]) < modelled(figures[16]),
              f"9 bits not cheaper than 16 on the Wi-Fi model: {figures}")

        fleet.stop_all()
    finally:
        fleet.cleanup()


def committee_members(fleet):
    """The committee fleet-init chose: the helpers, then robot-01, ... (read from a config)."""
    text = open(fleet.peers[0][1]).read()
    m = re.search(r"^committee = \[(.*)\]$", text, re.M)
    check(m is not None, "fleet-init --committee wrote no committee")
    return json.loads("[" + m.group(1) + "]")


def scenario_committee(tmp, robots, helpers, tasks, committee, security="semi-honest"):
    """Committee mode between real daemons: the optimum; every robot learns its own task; a
    client keeps links to the members only and says so in its status; members count every
    peer as linked. SECURITY (default semi-honest) is [auction] security."""
    robots, helpers, tasks, committee = int(robots), int(helpers), int(tasks), int(committee)
    extra = {"security": f'"{security}"'} if security != "semi-honest" else None
    fleet = Fleet(tmp, robots, helpers, committee=committee, extra_auction=extra)
    try:
        members = committee_members(fleet)
        check(len(members) == committee, f"committee {members}")
        fleet.start_all()
        values = ride_share(robots, tasks, 7 * robots + tasks)
        t0 = time.monotonic()
        submit_all(fleet, "c1", values)
        res = results(fleet, "c1", wait=300)
        wall = time.monotonic() - t0
        check_optimal(values, res)
        for pid, _, sock in fleet.peers:
            _, st = ctl_json(sock, "status")
            role = st["peer"].get("committee")
            check(role == ("member" if pid in members else "client"), f"{pid}: committee {role}")
            for p in st["peers"]:
                both_clients = pid not in members and p["id"] not in members
                want = "none" if both_clients else "up"
                check(p["link"] == want, f"{pid}: link to {p['id']} is {p['link']}, not {want}")
                check(p.get("committee") == (p["id"] in members), f"{pid}: {p}")
        out = ctl("status", "--socket", fleet.robots()[-1][2]).stdout
        if fleet.robots()[-1][0] not in members:
            check("committee client" in out, f"client status text: {out}")
        out = ctl("status", "--socket", fleet.peer(members[0])[2]).stdout
        check("committee member" in out and "(committee)" in out, f"member status text: {out}")
        _, st = ctl_json(fleet.peer(members[0])[2], "status")
        last = st.get("last_auction") or {}
        print(f"committee of {committee} ({', '.join(members)}), {robots} robots, {helpers} "
              f"helpers, {tasks} tasks, security {security}: optimum in {wall:.2f} s, "
              f"{last.get('iterations')} iterations, {last.get('rounds')} rounds, "
              f"{last.get('bytes_sent', 0) / 1e6:.2f} MB sent by {members[0]}")
        if security == "malicious":
            log = open(fleet.logs[members[0]], errors="replace").read()
            check("security malicious" in log, "the member's journal names malicious security")
        clients = [p for p in fleet.robots() if p[0] not in members]
        if clients:
            _, st = ctl_json(clients[0][2], "status")
            print(f"client {clients[0][0]}: {st['last_auction'].get('bytes_sent')} bytes sent")
        fleet.stop_all()
    finally:
        fleet.cleanup()


def scenario_committee_lost(tmp, who):
    """A committee client killed mid-auction, after it dealt its row: the members finish and
    every other robot reads its optimal task (the lost client's output is dropped). A member
    killed: the committee (every member needed) cannot compute without it, so every survivor
    ends the auction at once, the reason naming it and the quorum. The progress bound is short (2 s) and the auction
    long, so a client's one long wait for its task must not be taken for a stuck member."""
    # 1500 iterations: over 5 s at the derived 8 bits, so the auction is still running at the kill.
    submit_s = 30
    fleet = Fleet(tmp, 5, 1, extra_auction={"fixed_iterations": "1500"},
                  timeouts={"progress_ms": "2000", "submit_s": str(submit_s)}, committee=3)
    try:
        members = committee_members(fleet)
        fleet.start_all()
        values = ride_share(5, 4, 13)
        submit_all(fleet, "cl1", values)
        wait_running(fleet.peer(members[0])[2], "cl1")
        time.sleep(3)  # past the progress bound: the clients are still waiting, not aborted
        for pid, _, sock in fleet.robots():
            _, st = ctl_json(sock, "status")
            check((st.get("running") or {}).get("id") == "cl1", f"{pid} is no longer running")
        victim = ([p for p, _, _ in fleet.robots() if p not in members][-1] if who == "client"
                  else members[-1])
        t_kill = time.monotonic()
        fleet.kill(victim)
        others = [r for r in fleet.robots() if r[0] != victim]
        if who == "client":
            # Optimal over all five rows (the victim's was dealt): some task of the victim's
            # completes the survivors' tasks to an optimum.
            res = {pid: ctl_json(sock, "result", "--auction", "cl1", "--wait", "120", timeout=150)
                   for pid, _, sock in others}
            taken, total = set(), 0
            for i, (pid, _, _) in enumerate(fleet.robots()):
                if pid == victim:
                    continue
                rc, d = res[pid]
                check(d["state"] in ("assigned", "unassigned"), f"{pid}: {d}")
                if d["state"] == "assigned":
                    check(d["task"] not in taken, f"task {d['task']} given twice")
                    taken.add(d["task"])
                    total += values[i][d["task"]]
            vi = [p for p, _, _ in fleet.robots()].index(victim)
            best = max([total] + [total + values[vi][t] for t in range(4) if t not in taken])
            check(best == optimum(values), "the survivors' tasks are not part of an optimum")
            elapsed = time.monotonic() - t_kill
            print(f"client {victim} killed after dealing its row: every other robot's optimal "
                  f"task {elapsed:.1f} s after the kill")
        else:
            check_aborted_naming(others, "cl1", victim)
            elapsed = time.monotonic() - t_kill
            check(elapsed < 15, f"the abort took {elapsed:.1f} s after the kill")
            for pid, _, sock in others:
                _, d = ctl_json(sock, "result", "--auction", "cl1")
                check("not run again: below the quorum: 2 of 3 committee members linked"
                      in d.get("reason", ""), f"{pid}: {d}")
            print(f"member {victim} killed: every survivor aborted, naming it, {elapsed:.1f} s "
                  f"after the kill (submit timeout {submit_s} s)")
        fleet.stop_all()
    finally:
        fleet.cleanup()


# What one honest daemon may reach in resident memory under a hostile peer's floods (doc/threat-
# model.md, "Hostile peers"): its own baseline plus the bounded parking of one peer.
HOSTILE_RSS_BOUND_MB = 64


def vm_kb(pid, field):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    raise Fail(f"no {field} for pid {pid}")


def scenario_hostile(tmp, mode, hostile, frames, streams):
    import tomllib
    committee = 3 if mode == "committee" else 0
    robots = 5 if committee else 4
    fleet = Fleet(tmp, robots, 0, committee=committee)
    try:
        ids = sorted(p[0] for p in fleet.peers)
        members = committee_members(fleet) if committee else []
        # All robots: the least id, which dials every other daemon and is the coordinator.
        # Committee: a client, which the members dial; it reaches the other clients only through
        # the members' relayed aborts.
        attacker = next(i for i in ids if i not in members) if committee else ids[0]
        conf = tomllib.load(open(fleet.peer(attacker)[1], "rb"))
        fleet.start_all()
        fleet.kill(attacker)
        honest = [p for p in fleet.peers if p[0] != attacker]
        base = [hostile, "--id", attacker, "--index", str(ids.index(attacker)), "--parties",
                str(len(ids)), "--cert", conf["tls"]["certificate"], "--key", conf["tls"]["key"]]
        if committee:
            where = ["--listen", conf["peer"]["listen"].rsplit(":", 1)[1], "--accept",
                     str(len(members))]
        else:
            where = [a for p in conf["peers"] for a in ("--target", p["address"])]

        def run(*args, timeout=900):
            r = subprocess.run([*base, *where, *args], capture_output=True, text=True,
                               timeout=timeout)
            check(r.returncode == 0, f"privauction-hostile {args[1]}: exit {r.returncode}: "
                                     f"{r.stderr.strip()[:300]}")
            return json.loads(r.stdout)

        def alive():
            for pid, _, _ in honest:
                check(fleet.procs[pid].poll() is None,
                      f"{pid} exited ({fleet.procs[pid].returncode}) under the hostile peer")

        def honest_links_up():
            for pid, _, sock in honest:
                _, st = ctl_json(sock, "status")
                for p in st["peers"]:
                    if p["id"] != attacker and p["link"] not in ("up", "none"):
                        return False
            return True
        wait_for(honest_links_up, 30, "the honest daemons never linked with each other")
        rss0 = {pid: vm_kb(fleet.procs[pid].pid, "VmRSS") for pid, _, _ in honest}
        # 1. The one frame that crashed every daemon of a session.
        values = ride_share(robots, 4, 23)
        honest_robots = [r for r in fleet.robots() if r[0] != attacker]
        for (pid, _, sock), row in zip(fleet.robots(), values):
            if pid != attacker:
                r = ctl("submit", "--socket", sock, "--auction", "h1", "--values",
                        ",".join(map(str, row)))
                check(r.returncode == 0, f"{pid}: submit failed: {r.stderr.strip()}")
        out = run("--script", "attack", *([] if committee else ["--coordinator"]), timeout=300)
        check(all(t["attack"] == "closed" for t in out["targets"]), f"attack: {out}")
        alive()
        # The attacker's link is closed; the honest robots end h1 without it: aborted naming it,
        # or (before any output, issue 25) run again among themselves, optimally.
        rows = [row for (pid, _, _), row in zip(fleet.robots(), values) if pid != attacker]
        res = {}
        for pid, _, sock in honest_robots:
            rc, d = ctl_json(sock, "result", "--auction", "h1", "--wait", "60", timeout=90)
            res[pid] = (rc, d)
        if all(d["state"] == "aborted" for _, d in res.values()):
            check_aborted_naming(honest_robots, "h1", attacker)
            print(f"h1 aborted naming {attacker}")
        else:
            for pid, (rc, d) in res.items():
                check(d.get("attempts", 1) >= 2 and attacker not in d.get("participants", [attacker]),
                      f"{pid}: {d}")
            check_optimal(rows, res)
            print(f"h1 run again without {attacker}: optimal among the honest robots")
        # 2. Floods and 3. random frame streams, reconnecting after every close.
        flood = run("--script", "flood", "--frames", frames, "--seed", "2")
        alive()
        fuzz = run("--script", "fuzz", "--streams", streams, "--seed", "3")
        alive()
        peak = {pid: vm_kb(fleet.procs[pid].pid, "VmHWM") / 1024 for pid, _, _ in honest}
        rss = {pid: vm_kb(fleet.procs[pid].pid, "VmRSS") / 1024 for pid, _, _ in honest}
        worst = max(peak, key=peak.get)
        print(f"{mode}: {flood['frames']} flood frames and {fuzz['streams']} random streams "
              f"({fuzz['frames']} frames) from {attacker}; links closed by the daemons "
              f"{sum(t['closed'] for t in flood['targets'] + fuzz['targets'])} times; peak RSS "
              f"{peak[worst]:.1f} MB ({worst}; before {rss0[worst] / 1024:.1f} MB, after "
              f"{rss[worst]:.1f} MB); flood {flood['seconds']:.1f} s, fuzz {fuzz['seconds']:.1f} s")
        # Under AddressSanitizer freed memory sits in its quarantine (256 MB) and RSS says
        # nothing about the daemon's own bounds: there the run checks for crashes only.
        asan = any("libasan" in l for l in open(f"/proc/{fleet.procs[worst].pid}/maps"))
        for pid in peak:
            check(asan or peak[pid] <= HOSTILE_RSS_BOUND_MB,
                  f"{pid}: peak RSS {peak[pid]:.1f} MB > {HOSTILE_RSS_BOUND_MB} MB")
        if asan:
            print("AddressSanitizer build: the RSS bound is not checked (quarantine)")
        # 4. The real peer is back: an honest auction right after succeeds, optimally.
        fleet.start(attacker)
        wait_for(lambda: ctl("status", "--socket", fleet.peer(attacker)[2]).returncode == 0, 30,
                 f"{attacker} did not come back")
        values = ride_share(robots, 4, 29)
        time.sleep(1)
        wait_all_linked(fleet)
        submit_all(fleet, "h2", values)
        check_optimal(values, results(fleet, "h2"))
        fleet.stop_all()
    finally:
        fleet.cleanup()


def all_links_up(fleet):
    for _, _, sock in fleet.peers:
        _, st = ctl_json(sock, "status")
        if any(p["link"] not in ("up", "none") for p in st.get("peers", [])):
            return False
    return True


def run_caught_cheat(fleet, who, cheat, cheat_daemon, auction, values):
    """Restarts `who` as the test-only cheat daemon (PRIVAUCTION_TEST_CHEAT=cheat), runs
    `auction` on every robot and checks that each honest robot's ends in the same integrity
    abort with no task. Returns that reason; `who` stays the cheat daemon."""
    pid, _, sock = fleet.peer(who)
    fleet.kill(pid, signal.SIGTERM)
    fleet.start(pid, env=dict(os.environ, PRIVAUCTION_TEST_CHEAT=cheat), daemon=cheat_daemon)
    wait_for(lambda: ctl("status", "--socket", sock).returncode == 0, 30, "cheat restart")
    wait_for(lambda: all_links_up(fleet), 60, "links after the restart")
    submit_all(fleet, auction, values)
    reasons = set()
    for rpid, (rc, d) in results(fleet, auction).items():
        if rpid == who:
            continue
        check(d.get("state") == "aborted" and "integrity check failed" in d.get("reason", ""),
              f"{rpid}: the cheat {cheat} must end in the integrity abort, got {d}")
        check(d.get("task") is None, f"{rpid}: no task from a cheated auction")
        reasons.add(d["reason"])
    check(len(reasons) == 1, f"the honest robots' reasons differ: {reasons}")
    return reasons.pop()


def run_honest_malicious(fleet, auction, values, label, exact=None):
    """One honest auction in a malicious-mode fleet: optimal, finished in status; prints its
    figures under `label` and returns robot-01's journal for the caller's checks."""
    t0 = time.monotonic()
    submit_all(fleet, auction, values)
    res = results(fleet, auction)
    wall = time.monotonic() - t0
    check_optimal(values, res, exact=exact)
    _, st = ctl_json(fleet.peers[0][2], "status")
    last = st.get("last_auction") or {}
    check(last.get("id") == auction and last.get("state") == "finished",
          f"status last_auction {last}")
    print(f"{label}: optimal, submit to last result {wall:.2f} s; "
          f"{last.get('iterations')} iterations, {last.get('rounds')} rounds, "
          f"{last.get('bytes_sent', 0) / 1e6:.2f} MB sent by {fleet.peers[0][0]}")
    return open(fleet.logs["robot-01"], errors="replace").read()


def scenario_malicious(tmp, cheat_daemon):
    """Issue 27: five daemons with [auction] security = "malicious" run a 5 x 5 ride-share
    auction optimally (every product verified, every opening checked against all shares), and
    report it; robot-03 then runs the test-only daemon built with the cheat hook
    (privauctiond-test-cheat), which adds an error to a product it reshares (the additive attack
    no opening sees), and then, as a king, to what it sends back: each time every honest
    robot's auction aborts with the integrity error, none gets a task; last, a fleet where one daemon stays "semi-honest" is refused at session set-up,
    naming param.security, on every robot."""
    fleet = Fleet(tmp, 5, 0, extra_auction={"security": '"malicious"'})
    try:
        fleet.start_all()
        values = ride_share(5, 5, 2705)
        log = run_honest_malicious(fleet, "mal-1", values, "5 robots, security = malicious")
        # At 5 peers the cost model picks the king relay, which malicious mode covers.
        check("relay=king" in log and "security malicious" in log,
              "the journal names the king relay and malicious security")
        # robot-03 cheats: the test-only binary, with a consistent error in its 6th product
        # round (the additive attack), then as a king that alters what it sends back in its
        # 4th king round.
        for n, cheat in enumerate(("mul:5:1000", "king:3:1000")):
            reason = run_caught_cheat(fleet, "robot-03", cheat, cheat_daemon, f"mal-cheat-{n}",
                                      values)
            print(f"robot-03 cheating ({cheat}): all 4 honest robots aborted: {reason}")
        pid, _, sock = fleet.peer("robot-03")
        fleet.kill(pid, signal.SIGTERM)
        fleet.start(pid)
        wait_for(lambda: ctl("status", "--socket", sock).returncode == 0, 30, "honest restart")
        wait_for(lambda: all_links_up(fleet), 30, "links after the second restart")
        # One daemon set back to semi-honest: a mixed fleet, refused by name.
        pid, cfg, sock = fleet.peers[4]
        fleet.kill(pid, signal.SIGTERM)
        text = open(cfg).read()
        open(cfg, "w").write(set_key(text, "auction", "security", '"semi-honest"'))
        fleet.start(pid)
        wait_for(lambda: ctl("status", "--socket", sock).returncode == 0, 30, "restart")
        submit_all(fleet, "mal-2", values)
        res = results(fleet, "mal-2")
        for rpid, (rc, d) in res.items():
            check(d.get("state") in ("aborted", "failed") and
                  "param.security" in d.get("reason", ""),
                  f"{rpid}: a mixed fleet must be refused naming param.security, got {d}")
        print("a fleet with one semi-honest daemon: refused, naming param.security, on all 5")
        print("PASS")
    finally:
        fleet.cleanup()


def scenario_malicious_large(tmp, cheat_daemon):
    """Issue 27 past 12 computing peers: 13 daemons with security = "malicious" have no PRSS, so
    the randomness is interactive (every random sharing is recorded as dealt and checked, the
    masks' high parts are made of verified bits). A 13 x 4 ride-share auction (9 robots get no
    ride) runs optimally and the journal says why it costs more; then robot-07 runs the
    test-only cheat daemon and deals a share off its polynomial in its first random-bit round
    (bits:0:1000), then adds a consistent error to a product (mul:5:1000): each time every honest
    robot's auction aborts with the integrity error and none gets a task."""
    fleet = Fleet(tmp, 13, 0, extra_auction={"security": '"malicious"'})
    try:
        fleet.start_all()
        wait_for(lambda: all_links_up(fleet), 60, "the 78 links of 13 daemons")
        values = ride_share(13, 4, 2713)
        log = run_honest_malicious(
            fleet, "big-1", values,
            "13 robots x 4 rides, security = malicious, interactive randomness", hungarian_max)
        check("security malicious, interactive randomness" in log,
              "the journal names malicious security and interactive randomness")
        check("13 computing peers: past 12 there is no PRSS" in log and
              "[auction] committee" in log,
              "the start-up journal says why malicious mode costs more here, and what is cheaper")
        for n, cheat in enumerate(("bits:0:1000", "mul:5:1000")):
            reason = run_caught_cheat(fleet, "robot-07", cheat, cheat_daemon, f"big-cheat-{n}",
                                      values)
            print(f"robot-07 cheating ({cheat}): all 12 honest robots aborted: {reason}")
    finally:
        fleet.cleanup()


def scenario_malicious_committee(tmp, cheat_daemon):
    """Issue 27 in committee mode: 5 robots and a helper, a committee of 3 (robot-01, robot-02,
    helper-01), security = "malicious". An honest auction is optimal. Then the client robot-03
    runs the test-only cheat binary and deals one member a share off its row's polynomial
    (input:0:1000): the members' input check catches it, every robot's auction aborts with the
    integrity error, none gets a task. Then the member robot-02 does, lying in the output shares
    it sends the clients (output:0:1000): each client's own check of its shares catches it, and
    no client takes a task."""
    fleet = Fleet(tmp, 5, 1, committee=3, extra_auction={"security": '"malicious"'})
    try:
        members = committee_members(fleet)
        check(members == ["helper-01", "robot-01", "robot-02"] or
              sorted(members) == ["helper-01", "robot-01", "robot-02"], f"committee {members}")
        fleet.start_all()
        values = ride_share(5, 6, 2712)
        submit_all(fleet, "mc-1", values)
        check_optimal(values, results(fleet, "mc-1"))
        print("committee of 3, security = malicious: 5 x 6 optimal")
        clients = [p for p, _, _ in fleet.robots() if p not in members]
        for n, (who, cheat) in enumerate((("robot-03", "input:0:1000"),
                                          ("robot-02", "output:0:1000"))):
            pid, _, sock = fleet.peer(who)
            fleet.kill(pid, signal.SIGTERM)
            fleet.start(pid, env=dict(os.environ, PRIVAUCTION_TEST_CHEAT=cheat),
                        daemon=cheat_daemon)
            wait_for(lambda: ctl("status", "--socket", sock).returncode == 0, 30, "cheat restart")
            wait_for(lambda: all_links_up(fleet), 30, "links after the restart")
            submit_all(fleet, f"mc-cheat-{n}", values)
            res = results(fleet, f"mc-cheat-{n}")
            caught = 0
            for rpid, (rc, d) in res.items():
                if rpid == who:
                    continue
                if d.get("state") == "aborted":
                    check("integrity check failed" in d.get("reason", ""),
                          f"{rpid}: the cheat {cheat} must end in the integrity abort, got {d}")
                    caught += 1
                else:
                    # Only a member can finish when a member lies to the clients: its own
                    # task comes from the members' shares, which are right.
                    check(cheat.startswith("output") and rpid in members,
                          f"{rpid}: {d} after the cheat {cheat}")
                if rpid in clients:
                    check(d.get("task") is None, f"{rpid}: no task from a cheated auction")
            check(caught >= len(clients) - (1 if who in clients else 0),
                  f"only {caught} honest robots caught the cheat {cheat}")
            print(f"{who} cheating ({cheat}): {caught} honest robots aborted with the integrity "
                  f"error, no client took a task")
            fleet.kill(pid, signal.SIGTERM)
            fleet.start(pid)
            wait_for(lambda: ctl("status", "--socket", sock).returncode == 0, 30, "restart")
            wait_for(lambda: all_links_up(fleet), 30, "links after the restart")
    finally:
        fleet.cleanup()


SCENARIOS = {"malicious": scenario_malicious, "malicious_large": scenario_malicious_large, "malicious_committee": scenario_malicious_committee, "solve": scenario_solve, "hostile": scenario_hostile, "committee": scenario_committee,
             "committee_lost": scenario_committee_lost, "waiting": scenario_waiting, "kill": scenario_kill,
             "kill_final": scenario_kill_final, "watch": scenario_watch,
             "python_client": scenario_python_client, "cpp_client": scenario_cpp_client,
             "stop": scenario_stop, "unprovisioned": scenario_unprovisioned,
             "api": scenario_api, "group": scenario_group, "notify": scenario_notify,
             "secrets": scenario_secrets, "range": scenario_range}


def main(scenarios=None, prefix="privauction-fleet-"):
    """Runs the scenario argv names from `scenarios` (this file's by default; churn_test.py
    passes its own) in a fresh temporary directory, printing PASS, SKIP or FAIL with the tail
    of every daemon's log."""
    scenarios = scenarios or SCENARIOS
    name, args = sys.argv[3], sys.argv[4:]
    tmp = tempfile.mkdtemp(prefix=prefix)
    try:
        scenarios[name](tmp, *args)
    except Skip as e:
        # Reported as a skip (ctest SKIP_RETURN_CODE, tests/fleet/CMakeLists.txt), never a pass.
        print(f"SKIP: {e}")
        sys.exit(SKIP_EXIT)
    except Fail as e:
        print(f"FAIL: {e}")
        for log in sorted(os.listdir(os.path.join(tmp, "fleet"))) if os.path.isdir(
                os.path.join(tmp, "fleet")) else []:
            if log.endswith(".log") and name != "secrets":
                print(f"--- {log} (last lines)")
                print("".join(open(os.path.join(tmp, "fleet", log), errors="replace")
                              .readlines()[-15:]))
        sys.exit(1)
    finally:
        if os.environ.get("PRIVAUCTION_KEEP_TMP"):  # for a look at the daemons' logs
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    print("PASS")


if __name__ == "__main__":
    main()
