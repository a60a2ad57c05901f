#!/bin/sh
# The randomized signal stress (tests/stress_signals.sh; `make stress` runs
# ~40 iterations of every kind and moment) in a tiny fixed-seed version:
# seed 44's first 5 draws, every kind and moment allowed: a SIGKILL of the
# run and another of its resume=, SIGTERM near the end, SIGINT during a
# periodic save, a second SIGINT in the run after the switch.
cd "$(dirname "$0")/.." || exit 1
exec sh tests/stress_signals.sh 5 44
