#!/usr/bin/env bash
# The README's run command: sets up (idempotent), prints the paper's Tables II and III from
# the native CLI, builds the playground and serves it on 127.0.0.1 (Ctrl-C stops it).
set -euo pipefail
cd "$(dirname "$0")/.."
SETUP_SKIP_BROWSER=1 bash scripts/setup.sh
cargo build --release --locked --bin cloe
./target/release/cloe paper
bash scripts/build-web.sh
exec bash scripts/serve.sh "$@"
