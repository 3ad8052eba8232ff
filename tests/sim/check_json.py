#!/usr/bin/env python3
"""Runs privauction-sim with the given arguments and checks its JSON output.

usage: check_json.py SIM 'EXPR' [EXPR ...] -- ARGS...
Each EXPR is a Python expression over the parsed object `d` that must be true.
"""
import json
import subprocess
import sys

def main():
    sim = sys.argv[1]
    sep = sys.argv.index("--")
    exprs = sys.argv[2:sep]
    args = sys.argv[sep + 1:]
    proc = subprocess.run([sim] + args, capture_output=True, text=True, timeout=1200)
    if proc.returncode != 0:
        print(f"exit code {proc.returncode}: {proc.stderr.strip()}")
        return 1
    d = json.loads(proc.stdout)
    if args and args[0] == "auction" and "--plan-only" in args:
        required = ["plan_only", "robots", "tasks", "parties", "threshold", "variants"]
    elif args and args[0] == "auction":
        required = ["assignment", "iterations", "rounds", "messages_per_party",
                    "bytes_per_party", "wall_ms", "revealed"]
    else:
        required = ["op", "parties", "threshold", "count", "rounds", "messages_per_party",
                    "bytes_per_party", "wall_ms", "mismatches"]
    missing = [k for k in required if k not in d]
    if missing:
        print(f"missing fields: {missing}")
        return 1
    failed = [e for e in exprs if not eval(e, {}, {"d": d})]
    summary = {k: d[k] for k in required}
    print(json.dumps(summary))
    if failed:
        print(f"failed: {failed}")
        return 1
    return 0

if __name__ == "__main__":
    sys.exit(main())
