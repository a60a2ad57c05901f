#!/bin/sh
# The randomized signal stress (tests/stress_signals.sh; `make stress` runs
# ~40 iterations of every kind and moment) in a tiny fixed-seed version:
# 3 signals (SIGKILL, SIGTERM, SIGINT) in the run after the switch and
# near its end, with periodic checkpoints (the kinds and moments of the
# known failures it found are left to `make stress`: docs/reliability.md).
cd "$(dirname "$0")/.." || exit 1
STRESS_KINDS="INT TERM INT2 KILL" STRESS_MOMENTS="run end result" STRESS_EVERY="300 5000" \
    exec sh tests/stress_signals.sh 3 6
