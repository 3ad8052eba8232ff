"""A client of privauctiond's local API (doc/api.md), for robot software in Python.

    import privauction
    with privauction.Client() as c:                  # /run/privauctiond/api.sock
        c.submit("a17", [48, 74, 47], tasks=["r1", "r2", "r3"])
        r = c.result("a17", wait=120)                 # a Result
        print(r.state, r.task, r.task_name)

    for event in privauction.Client().watch("a17"):   # submitted, started, retried, result
        print(event.kind, event.auction)

Only the standard library. One request line out, one response line back, on a Unix socket
(newline-delimited JSON). Every error the daemon sends comes back as an exception whose class
names its code (privauction.OutOfRange for "out_of_range", ...), all subclasses of ApiError;
a daemon that cannot be reached raises DaemonUnavailable; a response of another API version
raises UnsupportedApi before anything is read from it.

Secrets: the values of a submit are sent to the daemon and never logged or put in an exception
message by this module.
"""

import json
import math
import os
import socket
import time
from dataclasses import dataclass, field
from typing import Iterator, List, Optional, Sequence, Tuple

__all__ = [
    "API_VERSION", "DEFAULT_SOCKET", "Client", "Result", "Event",
    "PrivauctionError", "DaemonUnavailable", "ProtocolError", "ApiError",
    "ride_share_row",
]

API_VERSION = 1
DEFAULT_SOCKET = "/run/privauctiond/api.sock"
MAX_RESPONSE_BYTES = 4 << 20


class PrivauctionError(Exception):
    """Anything this module raises."""


class DaemonUnavailable(PrivauctionError):
    """The daemon cannot be reached, closed the connection, or did not answer in time."""


class ProtocolError(PrivauctionError):
    """The daemon sent something that is not a response of API version 1."""


class ApiError(PrivauctionError):
    """An error response: `code` is the daemon's error code (doc/api.md, "Errors")."""

    code = "error"

    def __init__(self, code: str, message: str):
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message


# One class per error code of doc/api.md, named after it: out_of_range -> OutOfRange.
_CODES = ["bad_request", "too_large", "unknown_op", "bad_auction_id", "wrong_length",
          "out_of_range", "task_list_mismatch", "value_bits_mismatch", "already_submitted",
          "auction_running", "auction_finished", "not_a_robot", "unknown_auction", "busy",
          "timeout", "shutting_down", "unsupported_api", "auction_missed"]
_BY_CODE = {}
for _code in _CODES:
    _name = "".join(part.capitalize() for part in _code.split("_"))
    _BY_CODE[_code] = type(_name, (ApiError,), {"code": _code, "__doc__": f"error code {_code}"})
    globals()[_name] = _BY_CODE[_code]
    __all__.append(_name)


def _error(response: dict) -> ApiError:
    err = response.get("error") or {}
    code = str(err.get("code", "error"))
    return _BY_CODE.get(code, ApiError)(code, str(err.get("message", "")))


@dataclass
class Result:
    """This robot's result of one auction (doc/api.md, "Result object")."""
    auction: str
    state: str                      # pending | assigned | unassigned | aborted | missed
    task: Optional[int] = None      # assigned: the task's index
    task_name: Optional[str] = None
    reason: Optional[str] = None    # aborted, missed
    participants: List[str] = field(default_factory=list)
    attempts: int = 0

    @property
    def final(self) -> bool:
        return self.state != "pending"

    @classmethod
    def from_response(cls, r: dict) -> "Result":
        return cls(auction=str(r.get("auction", "")), state=str(r.get("state", "")),
                   task=r.get("task"), task_name=r.get("task_name"), reason=r.get("reason"),
                   participants=list(r.get("participants") or []),
                   attempts=int(r.get("attempts") or 0))


@dataclass
class Event:
    """One event of a watch (doc/api.md, "Watch")."""
    kind: str                       # submitted | started | retried | result
    auction: str
    tasks: int = 0
    attempt: int = 0
    participants: List[str] = field(default_factory=list)
    reason: Optional[str] = None    # retried
    result: Optional[Result] = None  # result
    raw: dict = field(default_factory=dict)


class Client:
    """One connection to privauctiond's API socket; opened at the first request.

    `socket_path` defaults to $PRIVAUCTIOND_SOCKET, else /run/privauctiond/api.sock. `timeout`
    bounds each request (a `result` with `wait` gets that much more). Not thread-safe: one
    Client per thread."""

    def __init__(self, socket_path: Optional[str] = None, timeout: float = 30.0):
        self.socket_path = socket_path or os.environ.get("PRIVAUCTIOND_SOCKET", DEFAULT_SOCKET)
        self.timeout = timeout
        self._sock: Optional[socket.socket] = None
        self._buf = b""

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        self._buf = b""

    # -- requests --------------------------------------------------------------------------

    def submit(self, auction: str, values: Sequence[int], tasks: Optional[Sequence[str]] = None,
               value_bits: Optional[int] = None) -> None:
        """Submits this robot's row (one integer per task, higher is better)."""
        if any(isinstance(v, bool) or not isinstance(v, int) for v in values):
            raise TypeError("values must be integers")
        req = {"op": "submit", "auction": auction, "values": list(values)}
        if tasks is not None:
            req["tasks"] = list(tasks)
        if value_bits is not None:
            req["value_bits"] = int(value_bits)
        self._call(req)

    def withdraw(self, auction: str) -> None:
        self._call({"op": "withdraw", "auction": auction})

    def result(self, auction: str, wait: float = 0) -> Result:
        """This robot's result; with `wait`, up to that many seconds for it to be final."""
        r = self._call({"op": "result", "auction": auction, "wait": wait},
                       timeout=self.timeout + max(0.0, float(wait)))
        return Result.from_response(r)

    def status(self) -> dict:
        """The status object of doc/api.md (peers, running, queued, waiting, last_auction)."""
        return self._call({"op": "status"})

    def watch(self, auction: Optional[str] = None,
              timeout: Optional[float] = None) -> Iterator[Event]:
        """Starts a watch at once (events from now on are kept for the caller) and returns an
        iterator over this daemon's auction events as they happen. With `auction`, that
        auction's only, ending after its result. `timeout` bounds the wait for each event
        (None: none); DaemonUnavailable when the daemon closes the stream. The connection
        carries nothing else while the watch runs: use another Client for requests."""
        req = {"op": "watch"}
        if auction is not None:
            req["auction"] = auction
        first = self._call(req)
        if first.get("watching") is not True:
            raise ProtocolError("the daemon did not start the watch")
        return self._events(auction, timeout)

    def _events(self, auction: Optional[str], timeout: Optional[float]) -> Iterator[Event]:
        while True:
            e = self._read(timeout)
            if e.get("ok") is not True:
                raise _error(e)
            kind = str(e.get("event", ""))
            event = Event(kind=kind, auction=str(e.get("auction", "")),
                          tasks=int(e.get("tasks") or 0), attempt=int(e.get("attempt") or 0),
                          participants=list(e.get("participants") or []),
                          reason=e.get("reason"), raw=e)
            if kind == "result":
                event.result = Result.from_response(e)
            yield event
            if auction is not None and kind == "result":
                return

    # -- the line protocol -----------------------------------------------------------------

    def _connect(self) -> socket.socket:
        if self._sock is None:
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            try:
                s.settimeout(self.timeout)
                s.connect(self.socket_path)
            except OSError as e:
                s.close()
                raise DaemonUnavailable(f"cannot connect to {self.socket_path}: {e.strerror or e}"
                                        " (is privauctiond running?)") from None
            self._sock = s
        return self._sock

    def _call(self, request: dict, timeout: Optional[float] = None) -> dict:
        s = self._connect()
        line = (json.dumps(request, separators=(",", ":")) + "\n").encode()
        try:
            s.settimeout(timeout if timeout is not None else self.timeout)
            s.sendall(line)
        except OSError as e:
            self.close()
            raise DaemonUnavailable(f"sending to {self.socket_path}: {e.strerror or e}") from None
        response = self._read(timeout if timeout is not None else self.timeout)
        if response.get("ok") is not True:
            raise _error(response)
        return response

    def _read(self, timeout: Optional[float]) -> dict:
        s = self._connect()
        deadline = None if timeout is None else time.monotonic() + timeout
        while b"\n" not in self._buf:
            if len(self._buf) > MAX_RESPONSE_BYTES:
                self.close()
                raise ProtocolError("a response line longer than 4 MiB")
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                raise DaemonUnavailable(f"no answer from privauctiond on {self.socket_path} "
                                        "in time")
            try:
                s.settimeout(left)
                chunk = s.recv(65536)
            except socket.timeout:
                continue
            except OSError as e:
                self.close()
                raise DaemonUnavailable(f"reading from {self.socket_path}: {e.strerror or e}") \
                    from None
            if not chunk:
                self.close()
                raise DaemonUnavailable(f"privauctiond on {self.socket_path} closed the connection")
            self._buf += chunk
        line, self._buf = self._buf.split(b"\n", 1)
        try:
            response = json.loads(line)
        except ValueError:
            raise ProtocolError("a response that is not JSON") from None
        if not isinstance(response, dict):
            raise ProtocolError("a response that is not a JSON object")
        api = response.get("api", API_VERSION)  # a daemon from before versions speaks API 1
        if api != API_VERSION:
            self.close()
            raise _BY_CODE["unsupported_api"](
                "unsupported_api", f"privauctiond on {self.socket_path} speaks API {api}; this "
                f"client speaks API {API_VERSION}")
        return response


def ride_share_row(robot: Tuple[float, float], rides: Sequence[Tuple[float, float]],
                   value_bits: int, max_distance: float) -> List[int]:
    """The paper's ride-share valuation: one value per ride, higher for a nearer pick-up.

    `robot` and each ride are (x, y) positions in one unit (metres, say); `max_distance` is the
    farthest a ride can be (public, the same on every robot, e.g. the diagonal of the service
    area). A ride at distance d gets round((2^(b-1) - 1) * (1 - d / max_distance)), d beyond
    max_distance counting as max_distance: 0 for the farthest, 2^(b-1) - 1 at the robot's own
    position, always inside the auction's range [-2^(b-1), 2^(b-1)) for value_bits b."""
    if not 2 <= value_bits <= 40:
        raise ValueError("value_bits must be 2 to 40")
    if not max_distance > 0:
        raise ValueError("max_distance must be positive")
    top = (1 << (value_bits - 1)) - 1
    row = []
    for x, y in rides:
        d = min(math.hypot(x - robot[0], y - robot[1]), max_distance)
        row.append(int(math.floor(top * (1.0 - d / max_distance) + 0.5)))  # half away from 0
    return row
