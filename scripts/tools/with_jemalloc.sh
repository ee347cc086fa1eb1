#!/bin/sh
# Runs a command with jemalloc as its allocator (LD_PRELOAD), an opt-in speed-up of
# the rollouts: a quarter of Drake's step time is glibc's malloc/free
# (docs/affordance.md, "Rollout speed"). The command's children inherit it: a local
# Ray started by the command (its raylet, hence its workers), a process pool. For
# a Ray cluster started apart (--ray-address), start it with this wrapper too.
#
#   scripts/tools/with_jemalloc.sh w2s rollouts --task grasp ... --backend ray
#
# The library: $W2S_JEMALLOC, or Debian's libjemalloc2 (apt-get install
# libjemalloc2). Without it the command is not run (nothing depends on jemalloc:
# run the command without this wrapper).
lib=${W2S_JEMALLOC:-/usr/lib/x86_64-linux-gnu/libjemalloc.so.2}
if [ ! -f "$lib" ]; then
    echo "with_jemalloc.sh: no $lib (apt-get install libjemalloc2, or set W2S_JEMALLOC); or run the command without this wrapper" >&2
    exit 2
fi
if [ "$#" -eq 0 ]; then
    echo "usage: with_jemalloc.sh COMMAND [ARGS...]" >&2
    exit 2
fi
LD_PRELOAD="$lib${LD_PRELOAD:+:$LD_PRELOAD}"
export LD_PRELOAD
exec "$@"
