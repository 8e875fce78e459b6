#!/bin/sh
# Runs the acquisition benchmark in a private network namespace (Aravis traffic stays on its lo).
# Usage: bench/run_acquire_bench.sh <build dir>/bench/lscal_acquire_bench [benchmark flags]
set -e
bin=$(readlink -f "$1"); shift
exec unshare -n sh -c 'ip link set lo up && LSCAL_IN_NETNS=1 exec "$0" "$@"' "$bin" "$@"
