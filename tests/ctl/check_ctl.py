#!/usr/bin/env python3
"""Contract tests of privauctionctl: usage errors, an unreachable daemon, the result exit codes
and the requests sent, against a tiny fake privauctiond that answers canned JSON lines on a Unix
socket; fleet-init's lines and files; the cert request/sign round trip; what `status` says
when the daemon cannot be reached (with the real privauctiond's --check).

usage: check_ctl.py CTL usage|unreachable|api|fleet|cert
       check_ctl.py CTL diagnose DAEMON
Exits 0 when every check passes, else prints what failed and exits 1. Submitted values never
appear in the output (the checks compare them silently).
"""
import json
import os
import shutil
import socket
import stat
import subprocess
import sys
import tempfile
import threading
import time
import tomllib

CTL = sys.argv[1]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


def run(args, stdin=None, env=None, timeout=60):
    return subprocess.run([CTL] + args, input=stdin, capture_output=True, text=True,
                          timeout=timeout, env=env)


def one_line(err):
    return err.strip() != "" and "\n" not in err.strip()


def case_usage(tmp):
    # (arguments, what the one-line reason must contain)
    table = [
        ([], "A subcommand is required"),
        (["frobnicate"], "frobnicate"),
        (["submit", "--values", "1,2"], "--auction is required"),
        (["submit", "--auction", "a1"], "--values is required"),
        (["submit", "--auction", "a b", "--values", "1"], "auction id may contain only"),
        (["submit", "--auction", "x" * 65, "--values", "1"], "1 to 64 characters"),
        (["submit", "--auction", "a1", "--values", "1,x,3"], "value 2 of 3 is not an integer"),
        (["submit", "--auction", "a1", "--values", "1,,3"], "value 2 of 3 is empty"),
        (["submit", "--auction", "a1", "--values", "1.5"], "value 1 of 1 is not an integer"),
        (["submit", "--auction", "a1", "--values", "99999999999999999999"],
         "value 1 of 1 does not fit in 64 bits"),
        (["submit", "--auction", "a1", "--values", ""], "no values given"),
        (["submit", "--auction", "a1", "--values", "1,2", "--tasks", "a"],
         "--tasks has 1 names for 2 values"),
        (["submit", "--auction", "a1", "--values", "1,2", "--tasks", "a,"],
         "task name 2 of 2 must be 1 to 256 bytes without control characters"),
        (["submit", "--auction", "a1", "--values", "1,2", "--tasks", "a," + "n" * 257],
         "task name 2 of 2 must be 1 to 256 bytes without control characters"),
        (["submit", "--auction", "a1", "--values", "1,2", "--tasks", "a,b\tc"],
         "task name 2 of 2 must be 1 to 256 bytes without control characters"),
        (["submit", "--auction", "a1", "--values", "1", "--value-bits", "41"],
         "not in range 2 to 40"),
        (["submit", "--auction", "a1", "--values", "1", "--value-bits", "1"],
         "not in range 2 to 40"),
        (["result", "--auction", "a1", "--wait", "3601"], "not in range 0 to 3600"),
        (["result", "--auction", "a1", "--wait", "soon"], "--wait"),
        (["result"], "--auction is required"),
        (["status", "--bogus"], "--bogus"),
        (["withdraw", "--auction", "a/b"], "auction id may contain only"),
        (["fleet-init", "--robots", "3"], "--dir is required"),
        (["fleet-init", "--dir", tmp + "/f", "--robots", "2"], "add a helper: --helpers 1"),
        (["fleet-init", "--dir", tmp + "/f", "--robots", "1", "--helpers", "1"],
         "at least 3 peers"),
        (["fleet-init", "--dir", tmp + "/f", "--robots", "0"], "not in range 1 to 256"),
        (["fleet-init", "--dir", tmp + "/f", "--robots", "3", "--base-port", "65534"],
         "do not fit 1 to 65535"),
        (["fleet-init", "--dir", tmp + "/" + "d" * 100, "--robots", "3"], "107 bytes"),
        (["cert"], "A subcommand is required"),
        (["cert", "request", "--id", "Robot_A", "--out", tmp], "peer id"),
        (["cert", "sign", "--ca", tmp, "--csr", "x", "--out", "y", "--days", "0"],
         "not in range 1 to 3650"),
    ]
    for args, want in table:
        r = run(args)
        name = " ".join(args) or "(no arguments)"
        check(r.returncode == 2, f"{name}: exit {r.returncode}, want 2 ({r.stderr.strip()})")
        check(one_line(r.stderr), f"{name}: stderr is not one line: {r.stderr!r}")
        check(want in r.stderr, f"{name}: stderr {r.stderr.strip()!r} lacks {want!r}")
        check(r.stdout == "", f"{name}: printed on stdout: {r.stdout!r}")
        # A bad value's text must never be echoed (a value is a secret).
        if "--values" in args and "x" in args[-1]:
            check("1,x,3" not in r.stderr, f"{name}: the values were echoed")
    r = run(["--help"])
    check(r.returncode == 0 and "fleet-init" in r.stdout, "--help does not list the commands")
    r = run(["result", "--help"])
    check(r.returncode == 0 and "--wait" in r.stdout, "result --help does not show --wait")


def case_unreachable(tmp):
    missing = tmp + "/no-daemon.sock"
    for args in (["status"], ["result", "--auction", "a1"], ["withdraw", "--auction", "a1"],
                 ["submit", "--auction", "a1", "--values", "1,2"]):
        r = run(args + ["--socket", missing])
        check(r.returncode == 1, f"{args[0]}: exit {r.returncode}, want 1")
        want = f"cannot connect to {missing}: No such file or directory (is privauctiond running?)"
        check(want in r.stderr, f"{args[0]}: stderr {r.stderr.strip()!r} lacks {want!r}")
    # A socket file nobody listens on: connection refused.
    dead = tmp + "/dead.sock"
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.bind(dead)
    s.close()
    r = run(["status", "--socket", dead])
    check(r.returncode == 1 and "Connection refused" in r.stderr,
          f"dead socket: exit {r.returncode}, stderr {r.stderr.strip()!r}")
    # The default socket path, named in the message.
    env = dict(os.environ)
    env.pop("PRIVAUCTIOND_SOCKET", None)
    if not os.path.exists("/run/privauctiond/api.sock"):
        r = run(["status"], env=env)
        check("cannot connect to /run/privauctiond/api.sock: No such file or directory "
              "(is privauctiond running?)" in r.stderr, f"default socket: {r.stderr.strip()!r}")
    env["PRIVAUCTIOND_SOCKET"] = missing
    r = run(["status"], env=env)
    check(missing in r.stderr, "PRIVAUCTIOND_SOCKET is not used")


class FakeDaemon:
    """Answers each request line with respond(request) (a str line, or None to hang up)."""

    def __init__(self, path, respond):
        self.requests = []
        self.respond = respond
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.sock.bind(path)
        self.sock.listen(8)
        self.sock.settimeout(60)
        self.thread = threading.Thread(target=self.serve, daemon=True)
        self.thread.start()

    def serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            with conn:
                conn.settimeout(30)
                buf = b""
                while b"\n" not in buf:
                    chunk = conn.recv(65536)
                    if not chunk:
                        break
                    buf += chunk
                if b"\n" not in buf:
                    continue
                request = json.loads(buf.split(b"\n")[0])
                self.requests.append(request)
                answer = self.respond(request)
                if answer is not None:
                    conn.sendall(answer.encode() + b"\n")

    def close(self):
        self.sock.close()


RESULTS = {
    "as": {"ok": True, "auction": "as", "state": "assigned", "task": 2, "task_name": "ride-2"},
    "un": {"ok": True, "auction": "un", "state": "unassigned", "task": None},
    "pe": {"ok": True, "auction": "pe", "state": "pending", "task": None},
    "ab": {"ok": True, "auction": "ab", "state": "aborted", "task": None,
           "reason": "peer robot-03 lost: link down (heartbeat timeout) at step 120"},
    "er": {"ok": False, "error": {"code": "unknown_auction", "message": "no auction er here"}},
    "odd": {"ok": True, "auction": "odd", "state": "exploded"},
    "v1": {"ok": True, "api": 1, "auction": "v1", "state": "pending", "task": None},
    "v2": {"ok": True, "api": 2, "auction": "v2", "state": "pending", "task": None},
}
STATUS = {
    "ok": True, "version": "0.1.0", "peer": {"id": "robot-01", "role": "robot"},
    "peers": [{"id": "robot-02", "role": "robot", "link": "up"},
              {"id": "helper-01", "role": "helper", "link": "down",
               "last_error": "connection refused"}],
    "running": {"id": "a7", "tasks": 5, "not_ready": []},
    "queued": [{"id": "a8", "tasks": 5, "not_ready": []}],
    "waiting": [{"id": "a9", "tasks": 5, "not_ready": ["robot-03", "robot-04"]}],
    "last_auction": {"id": "a6", "state": "finished", "iterations": 9, "rounds": 180,
                     "bytes_sent": 1234567, "prf_bytes": 45600000, "prg_bytes": 1000,
                     "duration_ms": 812.5},
}


def respond(request):
    op = request.get("op")
    auction = request.get("auction", "")
    if op == "result":
        if auction == "notjson":
            return "this is not json"
        if auction == "hangup":
            return None
        return json.dumps(RESULTS[auction])
    if op == "status":
        return json.dumps(STATUS)
    if op == "submit":
        if auction == "late":
            return json.dumps({"ok": False, "error": {"code": "auction_running",
                                                      "message": "auction late has started"}})
        return json.dumps({"ok": True, "auction": auction, "state": "accepted"})
    if op == "withdraw":
        return json.dumps({"ok": True, "auction": auction, "state": "withdrawn"})
    return json.dumps({"ok": False, "error": {"code": "unknown_op", "message": "?"}})


def case_api(tmp):
    path = tmp + "/api.sock"
    fake = FakeDaemon(path, respond)
    try:
        api_results(path, fake)
        api_submit(path, fake)
        api_status(path)
    finally:
        fake.close()


def api_results(path, fake):
    want = {"as": 0, "un": 0, "pe": 4, "ab": 3, "er": 1, "odd": 1, "notjson": 1, "hangup": 1,
            "v1": 4, "v2": 1}
    for auction, code in want.items():
        r = run(["result", "--auction", auction, "--socket", path])
        check(r.returncode == code, f"result {auction}: exit {r.returncode}, want {code} "
                                    f"({r.stderr.strip()})")
        rj = run(["result", "--auction", auction, "--socket", path, "--json"])
        check(rj.returncode == code, f"result --json {auction}: exit {rj.returncode}")
        if auction in ("as", "un", "pe", "ab"):
            d = json.loads(rj.stdout)
            check(d["auction"] == auction and d["state"] == RESULTS[auction]["state"],
                  f"result --json {auction}: {d}")
            check("task" in d and d["task"] == RESULTS[auction]["task"],
                  f"result --json {auction}: task {d.get('task')}")
            if auction == "ab":
                check("robot-03" in d.get("reason", ""), f"aborted reason missing: {d}")
            check(d.get("ok") is True, f"result --json {auction}: no ok, unlike the socket: {d}")
    r = run(["result", "--auction", "as", "--socket", path])
    check(r.stdout.strip() == "auction as: assigned task 2 (ride-2)", f"assigned: {r.stdout!r}")
    r = run(["result", "--auction", "v2", "--socket", path])
    check(f"privauctiond on {path} speaks API 2; this privauctionctl speaks API 1" in r.stderr,
          f"another API version: {r.stderr.strip()!r}")
    r = run(["result", "--auction", "ab", "--socket", path])
    check("aborted: peer robot-03 lost" in r.stdout, f"aborted: {r.stdout!r}")
    r = run(["result", "--auction", "er", "--socket", path])
    check("unknown_auction: no auction er here" in r.stderr, f"error response: {r.stderr!r}")
    fake.requests.clear()
    run(["result", "--auction", "pe", "--wait", "7", "--socket", path])
    check(fake.requests == [{"op": "result", "auction": "pe", "wait": 7}],
          f"result request: {fake.requests}")


def api_submit(path, fake):
    fake.requests.clear()
    r = run(["submit", "--auction", "s1", "--values", "5,-3,+7", "--tasks", "r0,r1,r2",
             "--socket", path])
    check(r.returncode == 0, f"submit: exit {r.returncode} ({r.stderr.strip()})")
    check(fake.requests == [{"op": "submit", "auction": "s1", "values": [5, -3, 7],
                             "tasks": ["r0", "r1", "r2"]}], "submit: wrong request sent")
    check("-3" not in r.stdout + r.stderr, "submit printed a value")
    fake.requests.clear()
    r = run(["submit", "--auction", "s2", "--values", "-", "--socket", path],
            stdin="12, 34,\n56\n")
    check(r.returncode == 0, f"submit --values -: exit {r.returncode} ({r.stderr.strip()})")
    check(fake.requests == [{"op": "submit", "auction": "s2", "values": [12, 34, 56]}],
          "submit --values -: wrong request sent")
    check("34" not in r.stdout + r.stderr, "submit --values - printed a value")
    fake.requests.clear()
    r = run(["submit", "--auction", "s5", "--values", "88,141", "--value-bits", "9",
             "--socket", path])
    check(r.returncode == 0, f"submit --value-bits: exit {r.returncode} ({r.stderr.strip()})")
    check(fake.requests == [{"op": "submit", "auction": "s5", "values": [88, 141],
                             "value_bits": 9}], "submit --value-bits: wrong request sent")
    r = run(["submit", "--auction", "s3", "--values", "-", "--socket", path], stdin="1,oops")
    check(r.returncode == 2 and "value 2 of 2 is not an integer" in r.stderr,
          f"submit bad stdin: exit {r.returncode} {r.stderr.strip()!r}")
    r = run(["submit", "--auction", "late", "--values", "1", "--socket", path])
    check(r.returncode == 1 and "auction_running" in r.stderr, f"refused submit: {r.stderr!r}")
    r = run(["submit", "--auction", "s4", "--values", "1", "--socket", path, "--json"])
    check(r.returncode == 0 and json.loads(r.stdout)["state"] == "accepted", "submit --json")
    fake.requests.clear()
    r = run(["withdraw", "--auction", "s4", "--socket", path])
    check(r.returncode == 0 and fake.requests == [{"op": "withdraw", "auction": "s4"}],
          f"withdraw: exit {r.returncode}, {fake.requests}")


def api_status(path):
    r = run(["status", "--socket", path])
    check(r.returncode == 0, f"status: exit {r.returncode}")
    for want in ("robot-01 (robot)", "peers: 1 of 2 linked", "helper-01", "down (connection "
                 "refused)", "running: a7 (5 tasks)", "not ready: robot-03, robot-04",
                 "a6 finished: 9 iterations, 180 rounds, 1.2 MB sent, 812 ms, "
                 "45.6 MB of PRF output"):
        check(want in r.stdout, f"status lacks {want!r}:\n{r.stdout}")
    r = run(["status", "--socket", path, "--json"])
    check(r.returncode == 0 and json.loads(r.stdout) == STATUS, "status --json is not the raw object")
    # Global options before the command, as with systemctl or git; the command's own win.
    r = run(["--socket", path, "--json", "status"])
    check(r.returncode == 0 and json.loads(r.stdout) == STATUS,
          f"--socket S --json status: exit {r.returncode} {r.stderr.strip()!r}")
    r = run(["--socket", path + ".missing", "status", "--socket", path])
    check(r.returncode == 0, f"the command's --socket did not win: {r.stderr.strip()!r}")
    r = run(["--socket", path, "result", "--auction", "as"])
    check(r.returncode == 0 and "assigned task 2" in r.stdout, f"--socket S result: {r.stdout!r}")


def mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


def openssl_verify(ca, cert, purpose):
    r = subprocess.run(["openssl", "verify", "-purpose", purpose, "-CAfile", ca, cert],
                       capture_output=True, text=True)
    return r.returncode == 0


def diagnose_env(**extra):
    """The daemon under test runs the check as the caller unless PRIVAUCTIOND_USER is given."""
    env = dict(os.environ, PRIVAUCTIOND_DAEMON=sys.argv[3], PRIVAUCTIOND_USER="")
    env.pop("PRIVAUCTIOND_CONFIG", None)
    env.update(extra)
    return env


def unprovisioned_config(tmp, where):
    """The shipped configuration with /etc/privauctiond/ moved to `where` (which stays empty)."""
    shipped = open(os.path.join(os.path.dirname(__file__), "..", "..", "etc",
                                "privauctiond.conf")).read()
    os.makedirs(where, exist_ok=True)
    conf = os.path.join(where, "privauctiond.conf")
    with open(conf, "w") as f:
        f.write(shipped.replace("/etc/privauctiond/", where + "/"))
    return conf


def check_diagnosis(r, name, wants):
    check(r.returncode == 1, f"{name}: exit {r.returncode}, want 1")
    check(r.stdout == "", f"{name}: printed on stdout: {r.stdout!r}")
    for want in wants:
        check(want in r.stderr, f"{name}: stderr lacks {want!r}:\n{r.stderr}")


def case_diagnose(tmp):
    sock = tmp + "/api.sock"
    etc = tmp + "/etc"
    conf = unprovisioned_config(tmp, etc)
    first = f"privauctionctl status: cannot connect to {sock}: No such file or directory " \
            "(is privauctiond running?)\n"
    provision = [f"{etc}/ca.pem: No such file or directory", f"tls.certificate: cannot read "
                 f"{etc}/robot-01.pem", f"tls.key: cannot read {etc}/robot-01.key", "exits 78",
                 f"privauctionctl cert request --id robot-01 --out {etc}",
                 "privauctionctl cert sign --ca CA_DIR --csr robot-01.csr --out robot-01.pem "
                 "--id robot-01", f"copy robot-01.pem back to {etc}/robot-01.pem",
                 "systemctl status privauctiond", "journalctl -u privauctiond"]
    for json_flag in ([], ["--json"]):
        r = run(["status", "--socket", sock, "--config", conf] + json_flag, env=diagnose_env())
        check(r.stderr.startswith(first), f"status {json_flag}: first line changed: {r.stderr!r}")
        check_diagnosis(r, f"unprovisioned {json_flag}", provision)
    r = run(["status", "--socket", sock], env=diagnose_env(PRIVAUCTIOND_CONFIG=conf))
    check_diagnosis(r, "PRIVAUCTIOND_CONFIG", provision)
    # No configuration is known for a socket of one's own: none is checked.
    r = run(["status", "--socket", sock], env=diagnose_env())
    check_diagnosis(r, "no config", [f"no configuration is known for {sock}: --config FILE"])
    check("--check" not in r.stderr, f"no config: a check ran: {r.stderr!r}")
    r = run(["status", "--socket", sock, "--config", conf],
            env=diagnose_env(PRIVAUCTIOND_DAEMON=tmp + "/no-daemon"))
    check_diagnosis(r, "no daemon", [f"cannot run {tmp}/no-daemon: No such file or directory",
                                     "journalctl -u privauctiond"])
    diagnose_provisioned(tmp)
    diagnose_closed(tmp, conf)
    diagnose_no_answer(tmp, conf)
    if os.geteuid() == 0:
        diagnose_as_other_users(tmp, sock)
    else:
        diagnose_socket_mode(tmp)


def diagnose_provisioned(tmp):
    """A usable set-up whose daemon is not running."""
    r = run(["fleet-init", "--dir", tmp + "/fleet", "--robots", "2", "--helpers", "1"])
    peer, conf, sock = r.stdout.splitlines()[0].split(" ")
    r = run(["status", "--socket", sock, "--config", conf], env=diagnose_env())
    check_diagnosis(r, "provisioned", ["finds the configuration, certificate and key usable",
                                       "sudo systemctl start privauctiond"])
    check("exits 78" not in r.stderr, f"provisioned: {r.stderr!r}")
    # Usable, but a socket accepted and hung up: not "just not running".
    path = tmp + "/closing-provisioned.sock"
    fake = FakeDaemon(path, lambda request: None)
    try:
        r = run(["status", "--socket", path, "--config", conf], env=diagnose_env())
        check_diagnosis(r, "provisioned, closed", ["usable; the daemon may be starting, "
                                                   "restarting or hung"])
        check("just not running" not in r.stderr, f"provisioned, closed: {r.stderr!r}")
    finally:
        fake.close()


def diagnose_closed(tmp, conf):
    """A socket that accepts and hangs up (systemd's socket while the service fails to start)."""
    path = tmp + "/closing.sock"
    fake = FakeDaemon(path, lambda request: None)
    try:
        r = run(["status", "--socket", path, "--config", conf], env=diagnose_env())
        check_diagnosis(r, "closed", [f"privauctiond on {path} closed the connection", "exits 78",
                                      "privauctionctl cert request --id robot-01"])
    finally:
        fake.close()


def diagnose_no_answer(tmp, conf):
    """A socket that accepts and never answers (systemd's, while the unit restarts): after the
    call timeout (30 s) the diagnosis still comes."""
    path = tmp + "/silent.sock"
    fake = FakeDaemon(path, lambda request: time.sleep(60))
    try:
        r = run(["status", "--socket", path, "--config", conf], env=diagnose_env(), timeout=90)
        check_diagnosis(r, "no answer", [f"no answer from privauctiond on {path} in time",
                                         "exits 78", "privauctionctl cert request --id robot-01"])
    finally:
        fake.close()


def as_nobody():
    return {"user": "nobody", "group": "nogroup", "extra_groups": []}


def diagnose_as_other_users(tmp, missing_sock):
    """Root: the check runs as the daemon's user; other users hear about groups and sudo."""
    open_dir = tmp + "/open"
    os.makedirs(open_dir)
    os.chmod(tmp, 0o755)
    # User nobody runs copies of the two programs from the open directory: the build tree may
    # sit in a 0700 directory (a clone under mktemp -d, a home directory) it cannot enter.
    ctl_open, daemon_open = open_dir + "/privauctionctl", open_dir + "/privauctiond"
    for src, dst in ((CTL, ctl_open), (sys.argv[3], daemon_open)):
        shutil.copy(src, dst)
        os.chmod(dst, 0o755)

    def as_user(**extra):
        return diagnose_env(PRIVAUCTIOND_DAEMON=daemon_open, **extra)

    conf = unprovisioned_config(tmp, open_dir + "/etc")
    r = run(["status", "--socket", missing_sock, "--config", conf],
            env=as_user(PRIVAUCTIOND_USER="nobody"))
    check_diagnosis(r, "as nobody", [", as user nobody, exits 78", "robot-01.key: No such file"])
    closed = tmp + "/closed"
    os.makedirs(closed, mode=0o700)
    conf_closed = unprovisioned_config(tmp, closed)
    r = run(["status", "--socket", missing_sock, "--config", conf_closed],
            env=as_user(PRIVAUCTIOND_USER="nobody"))
    check_diagnosis(r, "as nobody, closed dir", [f"cannot read {conf_closed}: Permission denied"])
    # A key made by root (0600) that the daemon's user may not read: root's own check would pass.
    r = run(["fleet-init", "--dir", open_dir + "/fleet", "--robots", "2", "--helpers", "1"])
    peer, conf_fleet, sock_fleet = r.stdout.splitlines()[0].split(" ")
    peer_dir = os.path.dirname(conf_fleet)
    for d in (open_dir + "/fleet", peer_dir):
        os.chmod(d, 0o755)
    os.chmod(conf_fleet, 0o644)
    key = f"{peer_dir}/{peer}.key"
    r = run(["status", "--socket", sock_fleet, "--config", conf_fleet],
            env=as_user(PRIVAUCTIOND_USER="nobody"))
    check_diagnosis(r, "as nobody, root's key", [
        f"tls.key: cannot read {key}: Permission denied",
        f"chgrp privauctiond {key} && chmod 0640 {key}"])
    # The caller is not root and may not read the configuration.
    sock = open_dir + "/none.sock"
    r = subprocess.run([ctl_open, "status", "--socket", sock, "--config", conf_closed],
                       capture_output=True, text=True, timeout=60, env=as_user(),
                       **as_nobody())
    check_diagnosis(r, "nobody, unreadable config", [f"user nobody may not read {conf_closed}",
                                                     "run the same command with sudo"])
    # The caller is not in the socket's group.
    path = open_dir + "/api.sock"
    fake = FakeDaemon(path, respond)
    try:
        os.chmod(path, 0o660)
        r = subprocess.run([ctl_open, "status", "--socket", path, "--config", conf],
                           capture_output=True, text=True, timeout=60, env=as_user(),
                           **as_nobody())
        check_diagnosis(r, "nobody, socket", [
            f"cannot connect to {path}: Permission denied",
            f"user nobody may not connect to {path} (owner root, group root, mode 0660)",
            "must be in the socket's group root (privauction under the package): "
            "sudo adduser nobody root, then log in again"])
        check("--check" not in r.stderr, f"nobody, socket: a check ran: {r.stderr!r}")
    finally:
        fake.close()


def diagnose_socket_mode(tmp):
    """Not root: a socket this user may not write to."""
    path = tmp + "/mine.sock"
    fake = FakeDaemon(path, respond)
    try:
        os.chmod(path, 0o400)
        r = run(["status", "--socket", path], env=diagnose_env())
        check_diagnosis(r, "socket mode", [f"may not connect to {path}", "must be in the "
                                           "socket's group"])
    finally:
        fake.close()


def case_fleet(tmp):
    d = tmp + "/fleet"
    r = run(["fleet-init", "--dir", d, "--robots", "4", "--helpers", "1", "--base-port", "7400"])
    check(r.returncode == 0, f"fleet-init: exit {r.returncode} ({r.stderr.strip()})")
    lines = r.stdout.splitlines()
    ids = ["robot-01", "robot-02", "robot-03", "robot-04", "helper-01"]
    check(len(lines) == 5, f"fleet-init printed {len(lines)} lines")
    check(mode(d + "/ca") == 0o700 and mode(d + "/ca/ca.key") == 0o600, "CA modes")
    for k, (line, pid) in enumerate(zip(lines, ids)):
        peer, conf, sock = line.split(" ")
        check(peer == pid, f"line {k}: id {peer}, want {pid}")
        check(conf == f"{d}/{pid}/privauctiond.conf" and sock == f"{d}/{pid}/api.sock",
              f"line {k}: {line}")
        with open(conf, "rb") as f:
            c = tomllib.load(f)
        check(set(c) == {"peer", "tls", "peers", "api", "log"}, f"{pid}: sections {sorted(c)}")
        check(c["peer"] == {"id": pid, "role": "helper" if pid.startswith("helper") else "robot",
                            "listen": f"127.0.0.1:{7400 + k}"}, f"{pid}: [peer] {c['peer']}")
        check(c["api"] == {"socket": sock}, f"{pid}: [api] {c['api']}")
        others = [p for p in ids if p != pid]
        check([p["id"] for p in c["peers"]] == others, f"{pid}: [[peers]] ids")
        check(all(p["address"] == f"127.0.0.1:{7400 + ids.index(p['id'])}" for p in c["peers"]),
              f"{pid}: [[peers]] addresses")
        tls = c["tls"]
        check(mode(tls["key"]) == 0o600 and mode(tls["certificate"]) == 0o644,
              f"{pid}: key/cert modes")
        check(openssl_verify(tls["ca"], tls["certificate"], "sslclient") and
              openssl_verify(tls["ca"], tls["certificate"], "sslserver"), f"{pid}: cert verify")
        san = subprocess.run(["openssl", "x509", "-in", tls["certificate"], "-noout", "-ext",
                              "subjectAltName"], capture_output=True, text=True).stdout
        check(f"DNS:{pid}" in san, f"{pid}: SAN {san!r}")
    # An existing fleet is never overwritten.
    r = run(["fleet-init", "--dir", d, "--robots", "3"])
    check(r.returncode == 1 and "not empty" in r.stderr, f"re-init: {r.returncode} {r.stderr!r}")
    r = run(["fleet-init", "--dir", tmp + "/j", "--robots", "2", "--helpers", "1", "--json"])
    j = json.loads(r.stdout)
    check([p["id"] for p in j["peers"]] == ["robot-01", "robot-02", "helper-01"], "--json ids")
    # More peers can be signed later with the kept CA.
    r = run(["cert", "request", "--id", "robot-05", "--out", tmp + "/r5"])
    check(r.returncode == 0, f"request: {r.stderr!r}")
    r = run(["cert", "sign", "--ca", d + "/ca", "--csr", tmp + "/r5/robot-05.csr",
             "--out", tmp + "/r5/robot-05.pem"])
    check(r.returncode == 0, f"sign with fleet CA: {r.stderr!r}")
    check(openssl_verify(d + "/ca/ca.pem", tmp + "/r5/robot-05.pem", "sslclient"),
          "late peer does not verify")


def case_cert(tmp):
    ca, robot = tmp + "/ca", tmp + "/robot"
    r = run(["cert", "init-ca", "--dir", ca])
    check(r.returncode == 0, f"init-ca: {r.stderr!r}")
    check(mode(ca) == 0o700 and mode(ca + "/ca.key") == 0o600 and mode(ca + "/ca.pem") == 0o644,
          "init-ca modes")
    r = run(["cert", "init-ca", "--dir", ca])
    check(r.returncode == 1 and "exists" in r.stderr, f"init-ca twice: {r.stderr!r}")
    r = run(["cert", "request", "--id", "robot-09", "--out", robot, "--json"])
    check(r.returncode == 0, f"request: {r.stderr!r}")
    paths = json.loads(r.stdout)
    check(mode(paths["key"]) == 0o600 and mode(paths["csr"]) == 0o644, "request modes")
    r = run(["cert", "request", "--id", "robot-09", "--out", robot])
    check(r.returncode == 1 and "--force" in r.stderr, f"request over a key: {r.stderr!r}")
    cert = robot + "/robot-09.pem"
    r = run(["cert", "sign", "--ca", ca, "--csr", paths["csr"], "--out", cert, "--days", "30",
             "--id", "robot-09"])
    check(r.returncode == 0 and "signed robot-09 for 30 days" in r.stdout, f"sign: {r.stderr!r}")
    check(openssl_verify(ca + "/ca.pem", cert, "sslserver"), "signed cert does not verify")
    key_pub = subprocess.run(["openssl", "pkey", "-in", paths["key"], "-pubout"],
                             capture_output=True, text=True).stdout
    cert_pub = subprocess.run(["openssl", "x509", "-in", cert, "-noout", "-pubkey"],
                              capture_output=True, text=True).stdout
    check(key_pub != "" and key_pub == cert_pub, "certificate key differs from the robot's key")
    r = run(["cert", "sign", "--ca", ca, "--csr", paths["csr"], "--out", cert])
    check(r.returncode == 1 and "exists" in r.stderr, "sign over an existing cert")
    r = run(["cert", "sign", "--ca", ca, "--csr", paths["csr"], "--out", tmp + "/x.pem",
             "--id", "robot-10"])
    check(r.returncode == 1 and "names robot-09, not robot-10" in r.stderr, f"--id: {r.stderr!r}")
    with open(tmp + "/bad.csr", "w") as f:
        f.write("-----BEGIN CERTIFICATE REQUEST-----\nAAAA\n-----END CERTIFICATE REQUEST-----\n")
    r = run(["cert", "sign", "--ca", ca, "--csr", tmp + "/bad.csr", "--out", tmp + "/bad.pem"])
    check(r.returncode == 1 and "not a PEM certificate request" in r.stderr, f"bad csr: {r.stderr!r}")
    check(not os.path.exists(tmp + "/bad.pem"), "a certificate was written for a bad request")
    os.chmod(ca + "/ca.key", 0o644)
    r = run(["cert", "sign", "--ca", ca, "--csr", paths["csr"], "--out", tmp + "/y.pem"])
    check(r.returncode == 1 and "chmod 600" in r.stderr, f"exposed CA key: {r.stderr!r}")


def main():
    case = sys.argv[2]
    with tempfile.TemporaryDirectory(prefix="ctl-") as tmp:
        globals()["case_" + case](tmp)
    for f in failures:
        print("FAIL:", f)
    print(f"{case}: {len(failures)} failure(s)")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
