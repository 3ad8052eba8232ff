#!/usr/bin/env python3
"""Runs SIM [COMMAND] --help; passes when it exits 0 and prints CLI11's generated usage.

usage: check_help.py SIM [COMMAND] --help
"""
import subprocess
import sys


def main():
    args = sys.argv[1:]
    p = subprocess.run(args, capture_output=True, text=True, timeout=60)
    if p.returncode != 0:
        print(f"exit {p.returncode}: {p.stderr.strip()}")
        return 1
    if "Usage:" not in p.stdout or "--help" not in p.stdout:
        print(f"no generated usage in: {p.stdout[:200]}")
        return 1
    # The command's own options are listed (spot checks).
    want = {"ops": "--parties", "auction": "--input", "party": "--fleet-dir", "pki": "--ids"}
    cmd = args[1] if len(args) > 2 else ""
    if cmd in want and want[cmd] not in p.stdout:
        print(f"{want[cmd]} missing from the help of {cmd}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
