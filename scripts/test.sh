#!/usr/bin/env bash
# The README's test command (and what .ci/run calls): sets up (idempotent), then runs every
# check and test suite:
#   fmt, clippy (native and wasm32), cargo test (native), wasm-bindgen-test in Node
#   (tests/web.rs), the book (mdbook build, internal links), native-vs-wasm bit agreement,
#   the headless-Chromium end-to-end tests of the page, of its embeds and of the built site
#   under a sub-path (node --test tests/js: page.test.mjs, embed.test.mjs, site.test.mjs and
#   the pure modules' unit tests).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export PATH="$HOME/.cargo/bin:$PATH"

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy (native, all targets)"
cargo clippy --all-targets --locked -- -D warnings
echo "== cargo clippy (wasm32 library and tests/web.rs)"
cargo clippy --target wasm32-unknown-unknown --lib --test web --locked -- -D warnings
echo "== cargo test (native)"
cargo test --locked
echo "== wasm-pack test --node (tests/web.rs)"
wasm-pack test --node --mode no-install -- --locked --test web --no-default-features
echo "== the book (mdbook build, internal links)"
bash scripts/build-book.sh
echo "== build: native CLI and the web site"
cargo build --release --locked --bin cloe
bash scripts/build-web.sh
bash scripts/build-site.sh --skip-builds
echo "== node --test tests/js (native vs wasm, end-to-end page, embeds and site in headless Chromium)"
node --test --test-concurrency=1 tests/js/
