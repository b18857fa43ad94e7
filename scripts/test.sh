#!/usr/bin/env bash
# Installs what is missing, checks that a Vulkan device is there, runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# Tests need a real device (they fail without one rather than skip); say so plainly first.
cargo run --quiet -p ashlar-cli -- info
cargo test --no-fail-fast "$@"
