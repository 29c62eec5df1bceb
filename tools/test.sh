#!/usr/bin/env bash
# Run the whole test suite: set up (install, configure, build) if needed, then ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh --no-run
ctest --test-dir build --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" "$@"
