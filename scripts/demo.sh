#!/usr/bin/env bash
# Installs what is missing and renders the demo scene (scenes/showcase.toml) to out/showcase.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo run --release --quiet -p ashlar-cli -- render scenes/showcase.toml -o out/showcase.png --stats "$@"
