#!/usr/bin/env bash
# Paired benchmark runs of two builds on this 2-core machine, whose speed
# swings up to 2x between hours: A and B at the same moment, one on each
# core (taskset), then swapped each pair, so both see the same neighbours.
#
#   tools/bench/paired.sh BENCH_BIN_A BENCH_BIN_B "criterion filter" [PAIRS]
#
# BENCH_BIN_*: criterion bench executables (`cargo build --release --bench
# impact`, then target/release/deps/impact-<hash>, copied aside per build).
# Prints criterion's middle estimate of each side per pair. Two copies of
# one binary show the noise floor.
set -euo pipefail
a=$1 b=$2 filter=$3 pairs=${4:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/a" "$work/b"
estimate() { grep -E 'time: +\[' "$1" | tail -1 | sed -E 's/.*\[[^ ]+ [^ ]+ ([^ ]+ [^ ]+) [^ ]+ [^ ]+\].*/\1/'; }
for i in $(seq 1 "$pairs"); do
    if (( i % 2 )); then ca=0 cb=1; else ca=1 cb=0; fi
    (cd "$work/a" && taskset -c $ca "$a" --bench "$filter" --warm-up-time 1 --measurement-time 5 --noplot > out 2>&1) &
    (cd "$work/b" && taskset -c $cb "$b" --bench "$filter" --warm-up-time 1 --measurement-time 5 --noplot > out 2>&1) &
    wait
    echo "pair $i: A $(estimate "$work/a/out")  B $(estimate "$work/b/out")"
done
