#!/usr/bin/env bash
# ctest server.load_claims: bench/server-load, bounded (DURATION seconds, CONNECTIONS connections,
# 40,000 queued jobs so the queue never empties): every 200 must be a real lease, none lost.
#   tests/server/load_test.sh PRISM_SERVER_BIN [DURATION] [CONNECTIONS]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
exec "$here/../../bench/server-load" --server "$1" --duration "${2:-3}" --connections "${3:-8}" --jobs 40000
