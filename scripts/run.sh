#!/usr/bin/env bash
# The README's run command: sets up (idempotent), prints the paper's Tables II and III from
# the native CLI, builds the site (the playground and the book, scripts/build-site.sh) and
# serves it on 127.0.0.1, printing the playground's and the book's URLs (Ctrl-C stops it).
# Options go to scripts/serve.mjs: --port N, --base /sub/path/.
set -euo pipefail
cd "$(dirname "$0")/.."
SETUP_SKIP_BROWSER=1 bash scripts/setup.sh
cargo build --release --locked --bin cloe
./target/release/cloe paper
bash scripts/build-site.sh
exec node scripts/serve.mjs --root site "$@"
