#!/usr/bin/env bash
# Installs what is missing and renders the demo scene to out/cube.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo run --release --quiet --bin ashlar -- render --demo cube -o out/cube.png "$@"
