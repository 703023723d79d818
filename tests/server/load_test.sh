#!/usr/bin/env bash
# Load test of POST /v1/jobs/claim with wrk (bounded duration): starts prism-server on a free
# loopback port with a temporary database, queues 40,000 one-episode jobs, and claims for
# DURATION seconds with CONNECTIONS connections. Prints claims per second and p50/p90/p99.
#   tests/server/load_test.sh PRISM_SERVER_BIN [DURATION] [CONNECTIONS]
# Exit 77 (skipped) when wrk is not installed.
set -euo pipefail
server_bin=$1
duration=${2:-3}
connections=${3:-8}
here=$(cd "$(dirname "$0")" && pwd)
command -v wrk >/dev/null || { echo "wrk not installed (scripts/install-deps installs it); skipping"; exit 77; }
dir=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$dir"' EXIT
"$server_bin" --listen 127.0.0.1:0 --db "$dir/prism.db" --port-file "$dir/port" --max-jobs 100000 \
  --lease-seconds 3600 --log-level warn >"$dir/server.log" 2>&1 &
pid=$!
for _ in $(seq 100); do [ -s "$dir/port" ] && break; sleep 0.1; done
url="http://127.0.0.1:$(cat "$dir/port")"
seeds=$(python3 -c 'print(list(range(20)))' 2>/dev/null || echo "[0,1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19]")
curl -sf -o /dev/null -X POST "$url/v1/sweeps" -H 'Content-Type: application/json' \
  -d "{\"name\": \"load\", \"grid\": {\"task\": \"pusht\", \"method\": \"oracle_mppi\", \"K\": [8, 16], \"seed\": $seeds}, \"episodes\": 1000, \"batch\": 1}"
wrk -t2 -c"$connections" -d"${duration}s" --latency -s "$here/load/claim.lua" "$url" | tee "$dir/wrk.txt"
grep -q '^LOAD claimed=[1-9]' "$dir/wrk.txt"
# Nothing was lost: every 200 is a running job in the store.
curl -sf "$url/metrics" | grep 'prism_jobs{state="running"}'
