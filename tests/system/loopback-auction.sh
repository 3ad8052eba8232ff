#!/bin/sh
# Runs inside a target root (chroot, own network namespace): a fleet of three robots on
# 127.0.0.1 from `privauctionctl fleet-init`, one installed privauctiond per robot, one auction.
#
#   loopback-auction.sh DIR NAME ROWS WAIT_S
#
# ROWS holds one comma-separated row per robot; each robot's `result --json` goes to
# DIR/result-K.json and each daemon's log to DIR/<id>/privauctiond.log. The daemons are stopped
# with SIGTERM at the end, also on failure. Every wait is bounded by WAIT_S seconds.
set -eu
dir=$1 name=$2 rows=$3 wait_s=$4

privauctionctl fleet-init --dir "$dir" --robots 3 --helpers 0 --base-port 7300 >"$dir.peers"
pids=""
stop() {
  for p in $pids; do kill -TERM "$p" 2>/dev/null || true; done
  for p in $pids; do wait "$p" 2>/dev/null || true; done
}
trap stop EXIT
while read -r id conf sock; do
  privauctiond --config "$conf" </dev/null >"$dir/$id/privauctiond.log" 2>&1 &
  pids="$pids $!"
done <"$dir.peers"

tries=$((wait_s * 5))
while read -r id conf sock; do
  i=0
  until privauctionctl status --socket "$sock" </dev/null >/dev/null 2>&1; do
    i=$((i + 1))
    if [ "$i" -ge "$tries" ]; then echo "$id: no API socket after $wait_s s" >&2; exit 1; fi
    sleep 0.2
  done
done <"$dir.peers"

k=0
while read -r id conf sock; do
  k=$((k + 1))
  sed -n "${k}p" "$rows" | privauctionctl submit --socket "$sock" --auction "$name" --values - \
    --tasks ride-1,ride-2,ride-3 >/dev/null
done <"$dir.peers"
k=0
waits=""
while read -r id conf sock; do
  k=$((k + 1))
  privauctionctl result --socket "$sock" --auction "$name" --wait "$wait_s" --json \
    </dev/null >"$dir/result-$k.json" &
  waits="$waits $!"
done <"$dir.peers"
rc=0
for w in $waits; do wait "$w" || rc=1; done
exit "$rc"
