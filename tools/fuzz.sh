#!/usr/bin/env bash
# Run the cargo-fuzz target `bodies` (fuzz/fuzz_targets/bodies.rs) for
# SECONDS (default 60) from the committed seeds, in a scratch corpus.
# Needs cargo-fuzz (`cargo install cargo-fuzz --locked`); on a stable
# toolchain its sanitizer-coverage flags need RUSTC_BOOTSTRAP=1. A crash
# leaves its input under fuzz/artifacts/bodies/: fix it and keep the input
# as a regression case in tests/fuzz_inputs.rs.
set -euo pipefail
secs=${1:-60}
cd "$(dirname "$0")/../fuzz"
corpus=$(mktemp -d)
trap 'rm -rf "$corpus"' EXIT
cp seeds/bodies/* "$corpus"/
RUSTC_BOOTSTRAP=1 cargo fuzz run --sanitizer none bodies "$corpus" -- \
    -max_total_time="$secs" -rss_limit_mb=4096 -timeout=10
