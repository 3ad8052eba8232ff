#!/usr/bin/env python3
"""An example robot program (Python): the paper's ride-share case.

Each robot computes its valuation row from its own position and the rides' pick-up points,
submits it to its own privauctiond, and waits for its own ride. Every robot of the auction runs
this with the same auction id, rides and value range; none learns another's position or ride.

    robot.py --auction r7 --position 12.5,40 --rides 10,42:80,15:55,60 \\
             [--value-bits 12] [--max-distance 150] [--socket PATH] [--wait 300]

Prints "ride 2 (55,60)" or "no ride" and exits 0; 3 if the auction aborted, 5 if it ran without
this robot (submit again under a new id), 1 if the daemon cannot be reached or refuses.
"""
import argparse
import sys

import privauction


def point(text):
    x, y = text.split(",")
    return float(x), float(y)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--auction", required=True)
    ap.add_argument("--position", required=True, type=point, help="x,y of this robot")
    ap.add_argument("--rides", required=True, help="x,y:x,y:... pick-up points, one per ride")
    ap.add_argument("--value-bits", type=int, default=12)
    ap.add_argument("--max-distance", type=float, default=150.0)
    ap.add_argument("--socket", default=None)
    ap.add_argument("--wait", type=float, default=300.0)
    a = ap.parse_args()
    rides = [point(p) for p in a.rides.split(":")]
    names = [f"ride-{i}" for i in range(len(rides))]
    row = privauction.ride_share_row(a.position, rides, a.value_bits, a.max_distance)
    try:
        with privauction.Client(a.socket, timeout=30) as c:
            c.submit(a.auction, row, tasks=names, value_bits=a.value_bits)
            for event in c.watch(a.auction, timeout=a.wait):
                if event.kind == "retried":
                    print(f"attempt {event.attempt} lost a robot; running again", file=sys.stderr)
                if event.result is not None:
                    r = event.result
                    break
    except privauction.PrivauctionError as e:
        print(f"robot.py: {e}", file=sys.stderr)
        return 1
    if r.state == "assigned":
        x, y = rides[r.task]
        print(f"ride {r.task} ({x:g},{y:g})")
        return 0
    if r.state == "unassigned":
        print("no ride")
        return 0
    print(f"auction {r.state}: {r.reason}", file=sys.stderr)
    return 5 if r.state == "missed" else 3


if __name__ == "__main__":
    sys.exit(main())
