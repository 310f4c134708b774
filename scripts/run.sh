#!/usr/bin/env bash
# Sets up (idempotent) and runs the main job: reproduces the paper's Tables II and III.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release --locked --bin cloe
./target/release/cloe paper "$@"
