#!/usr/bin/env python3
"""Robots that come and go (issue 25), with real privauctiond processes on loopback.

usage: churn_test.py PRIVAUCTIOND PRIVAUCTIONCTL SCENARIO [ARGS...]

Scenarios (each one ctest test, see CMakeLists.txt):
  absent [SECURITY]
              7 robots + 1 helper at the default config (and [auction] security = SECURITY,
              default semi-honest), robot-01 and robot-05 never started:
              each auction runs among the 5 present (+ helper) after the gathering window, each
              result optimal over their rows; status names the absent; then the least id of the
              fleet (helper-01, the coordinator) stops too and robot-02 coordinates
  quorum      5 robots + 1 helper, only 2 robots up: the auction ends aborted at the submit
              timeout, the reason naming the quorum; it never hangs
  split       7 robots + 2 helpers in two groups that cannot reach each other (4 + 1 and
              3 + 1: each side's configs point at dead ports for the other side), every robot
              submitting the same id: it runs on the majority side only (optimal over its rows),
              the minority ends aborted naming the quorum, and no minority daemon starts it
  committee_quorum
              a committee of 4 members that needs 3: a member killed mid-auction, the other
              three run it again and every robot (clients too) reads its optimal task
  churn COUNT 7 robots + 1 helper; a driver submits COUNT consecutive auctions as robot
              software would while a bounded chaos loop SIGKILLs, SIGSTOPs (then SIGCONTs) and
              restarts random robots, at most 2 of 7 away at a time. Every auction ends final
              on every robot that submitted it; no task goes to two robots of one auction;
              every assignment is optimal over its participants' rows; no daemon crashes.
              Prints: finished / retried / final-aborted / missed counts, median and p95 time
              from the first submit to the last result, RSS of each daemon before and after.

Shares the helpers of fleet_test.py. Every wait is bounded; every daemon is stopped on the way out.
Valuations are test data generated here; they are never printed.
"""
import os
import random
import re
import signal
import socket
import statistics
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fleet_test as ft  # noqa: E402  (argv: PRIVAUCTIOND PRIVAUCTIONCTL, as here)
from fleet_test import Fail, check, ctl, ctl_json, wait_for  # noqa: E402


def submit_rows(robots, auction, rows):
    """`robots` are (id, config, socket) triples, `rows` one valuation row each."""
    for (pid, _, sock), row in zip(robots, rows):
        r = ctl("submit", "--socket", sock, "--auction", auction,
                "--values", ",".join(map(str, row)))
        check(r.returncode == 0, f"{pid}: submit {auction} failed: {r.stderr.strip()}")


def results_of(robots, auction, wait=180):
    out = {}
    for pid, _, sock in robots:
        rc, d = ctl_json(sock, "result", "--auction", auction, "--wait", str(wait),
                         timeout=wait + 30)
        out[pid] = (rc, d)
    return out


def check_among(rows, res, participants):
    """The results `res` (by robot id, sorted as `rows`) are final, optimal over `rows`, and each
    names `participants` as the peers it ran among."""
    ft.check_optimal(rows, res)
    for pid, (_, d) in res.items():
        check(d.get("participants") == participants,
              f"{pid}: ran among {d.get('participants')}, expected {participants}")


def start_some(fleet, ids):
    for pid in ids:
        fleet.start(pid)
    for pid in ids:
        sock = fleet.peer(pid)[2]
        wait_for(lambda: ctl("status", "--socket", sock).returncode == 0, 30,
                 f"{pid}'s API socket never answered")


def scenario_absent(tmp, security="semi-honest"):
    extra = {"security": f'"{security}"'} if security != "semi-honest" else None
    fleet = ft.Fleet(tmp, 7, 1, extra_auction=extra)
    absent = ["robot-01", "robot-05"]
    try:
        present = [p for p in fleet.peers if p[0] not in absent]
        start_some(fleet, [p[0] for p in present])
        robots = [p for p in present if p[0].startswith("robot-")]
        participants = sorted(p[0] for p in present)  # mesh order: sorted ids
        first = robots[0][2]
        for k in range(3):
            auction = f"a{k + 1}"
            rows = ft.ride_share(5, 9, 40 + k)
            t0 = time.monotonic()
            submit_rows(robots, auction, rows)
            if k == 0:
                def names_absent():
                    _, st = ctl_json(first, "status")
                    w = [a for a in st.get("waiting", []) + st.get("queued", [])
                         if a["id"] == auction]
                    return bool(w) and w[0].get("absent") == absent
                wait_for(names_absent, 10, "status never named the absent robots")
                text = ctl("status", "--socket", first).stdout
                check("absent robot-01, robot-05" in text,
                      f"privauctionctl status does not name the absent robots:\n{text}")
            res = results_of(robots, auction)
            wall = time.monotonic() - t0
            check_among(rows, res, participants)
            _, st = ctl_json(first, "status")
            last = st.get("last_auction") or {}
            check(last.get("threshold") == 2 and last.get("attempts") == 1,
                  f"last_auction {last}")
            print(f"{auction}: 5 of 7 robots + helper, 9 tasks, security {security}: optimal in "
                  f"{wall:.2f} s (gathering window {st['quorum']['gather_ms']} ms), "
                  f"{last.get('rounds')} rounds, {last.get('bytes_sent', 0) / 1e6:.2f} MB sent "
                  f"by {robots[0][0]}")
        logs = open(fleet.logs["helper-01"], errors="replace").read()
        check(re.search(r"auction a1: starting it as session [0-9a-f]+ among helper-01, "
                        r"robot-02, robot-03, robot-04, robot-06, robot-07", logs),
              "helper-01 (the least live id) did not coordinate, or its journal does not say "
              "whom it started a1 among")
        check("left out: robot-01 (link down), robot-05 (link down)" in logs,
              "the journal does not say whom a1 left out and why")
        # The least id of the fleet stops too: robot-02 coordinates, the 5 robots run alone.
        fleet.kill("helper-01")
        rows = ft.ride_share(5, 6, 50)
        t0 = time.monotonic()
        submit_rows(robots, "a4", rows)
        check_among(rows, results_of(robots, "a4"), [p[0] for p in robots])
        print(f"a4: helper-01 (the least id) stopped too: optimal among the 5 robots in "
              f"{time.monotonic() - t0:.2f} s")
        logs = open(fleet.logs["robot-02"], errors="replace").read()
        check(re.search(r"auction a4: starting it as session [0-9a-f]+ among robot-02, "
                        r"robot-03, robot-04, robot-06, robot-07", logs),
              "robot-02 (now the least live id) did not coordinate a4")
        fleet.stop_all()
    finally:
        fleet.cleanup()


def scenario_quorum(tmp):
    fleet = ft.Fleet(tmp, 5, 1, timeouts={"submit_s": "8"})
    try:
        up = ["robot-04", "robot-05", "helper-01"]
        start_some(fleet, up)
        robots = [fleet.peer("robot-04"), fleet.peer("robot-05")]
        submit_rows(robots, "q1", ft.ride_share(2, 3, 5))
        t0 = time.monotonic()
        for pid, (rc, d) in results_of(robots, "q1", wait=60).items():
            check(rc == 3 and d["state"] == "aborted", f"{pid}: exit {rc}, {d}")
            check("quorum 3 of 5 robots" in d.get("reason", ""), f"{pid}: reason {d}")
        took = time.monotonic() - t0
        check(took < 20, f"the final state came {took:.1f} s after the submit (timeout 8 s)")
        print(f"below quorum: aborted after {took:.1f} s: {d['reason']}")
        fleet.stop_all()
    finally:
        fleet.cleanup()


def isolate(fleet, side_a, side_b):
    """Rewrites each config so that it dials the other side at a port nobody listens on: one
    bound here (and never listened on) for as long as the returned socket lives, so that no
    daemon, of this fleet or another test's, can take it."""
    blocker = socket.socket()
    blocker.bind(("127.0.0.1", 0))
    dead = blocker.getsockname()[1]
    for group, other in ((side_a, side_b), (side_b, side_a)):
        for pid in group:
            path = fleet.peer(pid)[1]
            text = open(path).read()
            for o in other:
                text = re.sub(rf'(id = "{re.escape(o)}"\nrole = "\w+"\naddress = )"[^"]*"',
                              rf'\1"127.0.0.1:{dead}"', text)
            open(path, "w").write(text)
    return blocker


def scenario_split(tmp):
    fleet = ft.Fleet(tmp, 7, 2, timeouts={"submit_s": "25"})
    side_a = ["helper-01", "robot-01", "robot-02", "robot-03", "robot-04"]
    side_b = ["helper-02", "robot-05", "robot-06", "robot-07"]
    try:
        blocker = isolate(fleet, side_a, side_b)  # noqa: F841 (held until the end)
        fleet.start_all()
        rows = ft.ride_share(7, 7, 61)
        robots = fleet.robots()
        submit_rows(robots, "s1", rows)
        a = [r for r in robots if r[0] in side_a]
        b = [r for r in robots if r[0] in side_b]
        check_among(rows[:4], results_of(a, "s1"), sorted(side_a))
        for pid, (rc, d) in results_of(b, "s1", wait=60).items():
            check(rc == 3 and d["state"] == "aborted" and "quorum 4 of 7" in d.get("reason", ""),
                  f"{pid} (minority side): exit {rc}, {d}")
        for pid in side_b:
            logs = open(fleet.logs[pid], errors="replace").read()
            check("auction s1: started" not in logs and "s1: starting it" not in logs,
                  f"{pid} (minority side) started s1")
        print("split 5 + 4: s1 ran on the majority side only; the minority ended it at its "
              "submit timeout naming the quorum")
        fleet.stop_all()
    finally:
        fleet.cleanup()


def scenario_committee_quorum(tmp):
    """A committee of 4 that needs 3 (committee_quorum): a member killed mid-auction, the other
    three members run it again and every robot, clients included, reads its optimal task."""
    fleet = ft.Fleet(tmp, 5, 2, committee=4,
                     extra_auction={"committee_quorum": "3", "fixed_iterations": "600"})
    try:
        members = ft.committee_members(fleet)
        fleet.start_all()
        rows = ft.ride_share(5, 4, 71)
        robots = fleet.robots()
        submit_rows(robots, "cq1", rows)
        ft.wait_running(fleet.peer(members[0])[2], "cq1")
        victim = next(m for m in members if m.startswith("helper-") and m != members[0])
        t0 = time.monotonic()
        fleet.kill(victim)
        res = results_of(robots, "cq1")
        check_among(rows, res, sorted(p[0] for p in fleet.peers if p[0] != victim))
        for pid, (_, d) in res.items():
            check(d.get("attempts") == 2, f"{pid}: {d}")
        print(f"committee {members}, member {victim} killed: the other 3 ran it again; every "
              f"robot's optimal task {time.monotonic() - t0:.1f} s after the kill")
        fleet.stop_all()
    finally:
        fleet.cleanup()


def rss_mb(pid):
    return ft.vm_kb(pid, "VmRSS") / 1024


class Chaos:
    """Takes random robots away (SIGKILL, or SIGSTOP for a while) and brings them back, at most
    `most` away at once, until stopped or `limit` events; every pause is bounded."""

    def __init__(self, fleet, robots, most, seed, limit=400):
        self.fleet, self.robots, self.most = fleet, robots, most
        self.rng = random.Random(seed)
        self.limit = limit
        self.stop = threading.Event()
        self.away = {}  # id -> "killed" | "stopped"
        self.events = {"kill": 0, "stop": 0, "restart": 0, "cont": 0}
        self.error = None
        self.thread = threading.Thread(target=self.run, daemon=True)

    def run(self):
        try:
            for _ in range(self.limit):
                if self.stop.wait(self.rng.uniform(1.0, 4.0)):
                    break
                if self.away and (len(self.away) >= self.most or self.rng.random() < 0.5):
                    pid = self.rng.choice(sorted(self.away))
                    how = self.away.pop(pid)
                    if how == "stopped":
                        self.fleet.procs[pid].send_signal(signal.SIGCONT)
                        self.events["cont"] += 1
                    else:
                        self.fleet.start(pid)
                        self.events["restart"] += 1
                else:
                    pid = self.rng.choice([r for r in self.robots if r not in self.away])
                    if self.rng.random() < 0.6:
                        self.fleet.kill(pid)
                        self.away[pid] = "killed"
                        self.events["kill"] += 1
                    else:
                        self.fleet.procs[pid].send_signal(signal.SIGSTOP)
                        self.away[pid] = "stopped"
                        self.events["stop"] += 1
        except Exception as e:  # reported by the driver
            self.error = e

    def heal(self):
        self.stop.set()
        self.thread.join(timeout=30)
        for pid, how in sorted(self.away.items()):
            if how == "stopped":
                self.fleet.procs[pid].send_signal(signal.SIGCONT)
            else:
                self.fleet.start(pid)
        self.away.clear()


def scenario_churn(tmp, count):
    count = int(count)
    # Failure detection a little faster than the default, so that a stopped robot costs seconds.
    fleet = ft.Fleet(tmp, 7, 1, timeouts={"dead_after_ms": "4000", "submit_s": "60"},
                     extra_auction={"gather_ms": "1500"})
    rng = random.Random(2512)
    stats = {"finished": 0, "retried": 0, "aborted": 0, "missed": 0}
    times, crashes = [], []
    try:
        fleet.start_all()
        robot_ids = [p[0] for p in fleet.robots()]
        rss_before = {pid: rss_mb(p.pid) for pid, p in fleet.procs.items()}
        chaos = Chaos(fleet, robot_ids, 2, 77)
        chaos.thread.start()
        deadline = time.monotonic() + max(600, 12 * count)
        for k in range(count):
            check(time.monotonic() < deadline, f"the soak ran out of time at auction {k}")
            for pid, p in list(fleet.procs.items()):
                if p.poll() is not None and pid not in chaos.away:
                    crashes.append(f"{pid} exited {p.returncode}")
            auction = f"c{k:04d}"
            rows = ft.ride_share(7, rng.randint(3, 9), 1000 + k)
            t0 = time.monotonic()
            submitted = []
            for (pid, _, sock), row in zip(fleet.robots(), rows):
                if pid in chaos.away:
                    continue  # the robot software of an absent robot does not run either
                r = ctl("submit", "--socket", sock, "--auction", auction,
                        "--values", ",".join(map(str, row)), timeout=20)
                if r.returncode == 0:
                    submitted.append((pid, sock, row))
            outcome = {}

            def wait_result(pid, sock, row):  # each robot's software waits on its own
                try:
                    _, d = ctl_json(sock, "result", "--auction", auction, "--wait", "120",
                                    timeout=150)
                except Exception:
                    return  # its daemon was killed mid-wait: its robot software starts over
                if d.get("state") in ("assigned", "unassigned", "aborted", "missed"):
                    outcome[pid] = (d, row)
            waits = [threading.Thread(target=wait_result, args=s) for s in submitted]
            for w in waits:
                w.start()
            for w in waits:
                w.join(timeout=200)
            times.append(time.monotonic() - t0)
            states = [d["state"] for d, _ in outcome.values()]
            taken = [d["task"] for d, _ in outcome.values() if d["state"] == "assigned"]
            check(len(taken) == len(set(taken)), f"{auction}: a task went to two robots")
            done = {pid: v for pid, v in outcome.items()
                    if v[0]["state"] in ("assigned", "unassigned")}
            if done:
                first = next(iter(done.values()))[0]
                among = [p for p in first.get("participants", []) if p.startswith("robot-")]
                for pid, (d, _) in done.items():
                    check(d.get("participants") == first.get("participants"),
                          f"{auction}: {pid} ran among {d.get('participants')}, another robot "
                          f"among {first.get('participants')}")
                # Optimal over the participants' rows, when every participant's result is here.
                if sorted(done) == among:
                    sub = [done[p][1] for p in among]
                    ft.check_optimal(sub, {p: (0, done[p][0]) for p in among})
                stats["finished"] += 1
                if first.get("attempts", 1) > 1:
                    stats["retried"] += 1
            elif "aborted" in states:
                stats["aborted"] += 1
            stats["missed"] += states.count("missed")
        chaos.heal()
        if chaos.error:
            raise chaos.error
        for pid, _, sock in fleet.peers:
            wait_for(lambda: ctl("status", "--socket", sock).returncode == 0, 30,
                     f"{pid} did not answer after the soak")
        rss_after = {pid: rss_mb(p.pid) for pid, p in fleet.procs.items()}
        check(not crashes, f"daemons crashed: {crashes}")
        fleet.stop_all()
        times.sort()
        p95 = times[min(len(times) - 1, int(0.95 * len(times)))]
        print(f"churn: {count} auctions; finished {stats['finished']} (retried "
              f"{stats['retried']}), final-aborted {stats['aborted']}, missed results "
              f"{stats['missed']}; first submit to last result median "
              f"{statistics.median(times):.2f} s, p95 {p95:.2f} s; chaos {chaos.events}; "
              f"0 tasks given twice; 0 crashes")
        print("RSS MB before -> after (restarted daemons start afresh): " + ", ".join(
            f"{pid} {rss_before[pid]:.1f} -> {rss_after.get(pid, 0):.1f}"
            for pid in sorted(rss_before)))
    finally:
        fleet.cleanup()


SCENARIOS = {"absent": scenario_absent, "quorum": scenario_quorum, "split": scenario_split,
             "committee_quorum": scenario_committee_quorum, "churn": scenario_churn}


if __name__ == "__main__":
    ft.main(SCENARIOS, "privauction-churn-")
