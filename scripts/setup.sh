#!/usr/bin/env bash
# Installs what a fresh machine of this project's kind lacks. Idempotent: skips what is present.
# Core (native) needs only the Rust toolchain that the machine image provides.
set -euo pipefail
cd "$(dirname "$0")/.."

log() { printf '[setup] %s\n' "$*" >&2; }

command -v cargo >/dev/null || { log "cargo not found: this project needs the machine's Rust toolchain"; exit 1; }

# rustfmt and clippy are used by scripts/test.sh; they ship with the image's toolchain.
for c in fmt clippy; do
  if ! cargo "$c" --version >/dev/null 2>&1; then
    log "installing rustup component $c"
    rustup component add "${c/fmt/rustfmt}" || log "could not add $c (offline?); its check will be skipped"
  fi
done

# Fetch crates once so later builds work without re-resolving.
cargo fetch --locked >/dev/null 2>&1 || cargo fetch >/dev/null
log "native toolchain ready"
