"""The Python client alone (client/python/privauction): the valuation helper, and the protocol
against a scripted stand-in for the daemon on a Unix socket in a temporary directory (typed
errors, the version check, a closed connection, watch). Against real daemons:
tests/fleet/fleet_test.py, scenario python_client."""
import json
import os
import socket
import tempfile
import threading
import unittest

import privauction


class Scripted:
    """Serves one connection: for each request line it reads, sends the next scripted lines."""

    def __init__(self, replies):
        self.dir = tempfile.mkdtemp(prefix="privauction-py-")
        self.path = os.path.join(self.dir, "api.sock")
        self.server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.server.bind(self.path)
        self.server.listen(1)
        self.server.settimeout(10)
        self.requests = []
        self.replies = list(replies)
        self.thread = threading.Thread(target=self.serve, daemon=True)
        self.thread.start()

    def serve(self):
        conn, _ = self.server.accept()
        conn.settimeout(10)
        f = conn.makefile("rb")
        for lines in self.replies:
            line = f.readline()
            if not line:
                break
            self.requests.append(json.loads(line))
            for out in lines:
                conn.sendall((json.dumps(out) + "\n").encode() if isinstance(out, dict) else out)
        conn.close()

    def close(self):
        self.thread.join(10)
        self.server.close()
        os.unlink(self.path)
        os.rmdir(self.dir)


class RideShareRow(unittest.TestCase):
    def test_nearer_is_higher_and_every_value_is_in_range(self):
        row = privauction.ride_share_row((0, 0), [(0, 0), (30, 40), (300, 400), (60, 80)], 8, 100)
        self.assertEqual(row, [127, 64, 0, 0])  # 50 m of 100: half; beyond the maximum: 0
        for bits in (2, 12, 16, 40):
            top = (1 << (bits - 1)) - 1
            r = privauction.ride_share_row((0, 7), [(x, 7) for x in range(0, 200, 7)], bits, 150)
            self.assertTrue(all(0 <= v <= top for v in r))
            self.assertEqual(len(r), 29)
            self.assertEqual(r, sorted(r, reverse=True))  # the rides lie ever farther away
            self.assertTrue(all(isinstance(v, int) for v in r))

    def test_bad_parameters(self):
        with self.assertRaises(ValueError):
            privauction.ride_share_row((0, 0), [(1, 1)], 1, 100)
        with self.assertRaises(ValueError):
            privauction.ride_share_row((0, 0), [(1, 1)], 8, 0)


class Protocol(unittest.TestCase):
    def test_submit_and_result(self):
        s = Scripted([[{"ok": True, "api": 1, "auction": "a1", "state": "accepted"}],
                      [{"ok": True, "api": 1, "auction": "a1", "state": "assigned", "task": 2,
                        "task_name": "r3", "participants": ["robot-01", "robot-02"],
                        "attempts": 1}]])
        try:
            with privauction.Client(s.path, timeout=5) as c:
                c.submit("a1", [5, -3, 9], tasks=["r1", "r2", "r3"], value_bits=8)
                r = c.result("a1", wait=1)
        finally:
            s.close()
        self.assertEqual(s.requests[0], {"op": "submit", "auction": "a1", "values": [5, -3, 9],
                                         "tasks": ["r1", "r2", "r3"], "value_bits": 8})
        self.assertEqual(s.requests[1], {"op": "result", "auction": "a1", "wait": 1})
        self.assertEqual((r.state, r.task, r.task_name, r.attempts), ("assigned", 2, "r3", 1))
        self.assertTrue(r.final)

    def test_error_codes_are_typed(self):
        s = Scripted([[{"ok": False, "api": 1, "error": {"code": "out_of_range",
                                                         "message": "value 2 of 3 is outside"}}]])
        try:
            with privauction.Client(s.path, timeout=5) as c:
                with self.assertRaises(privauction.OutOfRange) as e:
                    c.submit("a1", [1, 2, 3])
        finally:
            s.close()
        self.assertIsInstance(e.exception, privauction.ApiError)
        self.assertEqual(e.exception.code, "out_of_range")
        self.assertNotIn("[1, 2, 3]", str(e.exception))

    def test_another_api_version_is_refused(self):
        s = Scripted([[{"ok": True, "api": 2, "peer": {"id": "robot-01"}}]])
        try:
            with privauction.Client(s.path, timeout=5) as c:
                with self.assertRaises(privauction.UnsupportedApi):
                    c.status()
        finally:
            s.close()

    def test_a_closed_connection_and_no_daemon(self):
        s = Scripted([[]])  # reads the request, answers nothing, closes
        try:
            with privauction.Client(s.path, timeout=5) as c:
                with self.assertRaises(privauction.DaemonUnavailable):
                    c.status()
        finally:
            s.close()
        with self.assertRaises(privauction.DaemonUnavailable):
            privauction.Client("/nonexistent/api.sock").status()
        with self.assertRaises(TypeError):
            privauction.Client("/nonexistent/api.sock").submit("a1", [1.5])

    def test_watch_of_one_auction_ends_after_its_result(self):
        s = Scripted([[{"ok": True, "api": 1, "watching": True, "auction": "a1"},
                       {"ok": True, "api": 1, "event": "started", "auction": "a1", "tasks": 3,
                        "attempt": 1, "participants": ["robot-01", "robot-02", "robot-03"]},
                       {"ok": True, "api": 1, "event": "retried", "auction": "a1", "attempt": 1,
                        "reason": "aborted at step 9: robot-01 reports robot-03 lost"},
                       {"ok": True, "api": 1, "event": "result", "auction": "a1",
                        "state": "unassigned", "task": None, "attempts": 2}]])
        try:
            with privauction.Client(s.path, timeout=5) as c:
                events = list(c.watch("a1", timeout=5))
        finally:
            s.close()
        self.assertEqual(s.requests[0], {"op": "watch", "auction": "a1"})
        self.assertEqual([e.kind for e in events], ["started", "retried", "result"])
        self.assertEqual(events[0].participants, ["robot-01", "robot-02", "robot-03"])
        self.assertEqual(events[1].attempt, 1)
        self.assertEqual(events[2].result.state, "unassigned")
        self.assertEqual(events[2].result.attempts, 2)


if __name__ == "__main__":
    unittest.main()
