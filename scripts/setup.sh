#!/usr/bin/env bash
# Installs what a fresh machine of this project's kind lacks (Debian 12 + the image's Rust
# toolchain, Node and npm). Idempotent: every step checks first and skips what is present.
#   - rustfmt/clippy components, the wasm32-unknown-unknown target
#   - wasm-bindgen-cli at exactly the version of wasm-bindgen in Cargo.lock, wasm-pack
#   - mdBook 0.5.4 (the documentation book in docs/, scripts/build-book.sh)
#   - npm packages of package-lock.json (uplot for the page, playwright-core for e2e tests)
#   - Debian's chromium and chromium-driver (end-to-end tests)
#   - Python's jsonschema (the scenario schema's validation test)
# SETUP_SKIP_BROWSER=1 skips the browser (e.g. for the run command only).
set -euo pipefail
cd "$(dirname "$0")/.."

log() { printf '[setup] %s\n' "$*" >&2; }
have() { command -v "$1" >/dev/null 2>&1; }

have cargo || { log "cargo not found: this project needs the machine's Rust toolchain"; exit 1; }
export PATH="$HOME/.cargo/bin:$PATH"

for c in fmt clippy; do
  if ! cargo "$c" --version >/dev/null 2>&1; then
    log "adding rustup component $c"
    rustup component add "${c/fmt/rustfmt}"
  fi
done

if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
  log "adding target wasm32-unknown-unknown"
  rustup target add wasm32-unknown-unknown
fi

# wasm-bindgen-cli must match the wasm-bindgen crate exactly (pinned with = in Cargo.toml).
wb_version=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/[^0-9.]/, ""); print; exit }' Cargo.lock)
if ! wasm-bindgen --version 2>/dev/null | grep -q " ${wb_version}\$"; then
  log "installing wasm-bindgen-cli ${wb_version} (a few minutes; not --locked: its lockfile pins a crate the registry here lacks)"
  cargo install wasm-bindgen-cli --version "=${wb_version}" --force
fi
if ! have wasm-pack; then
  log "installing wasm-pack (about 2 minutes)"
  cargo install wasm-pack --locked
fi
mdbook_version=0.5.4
if ! mdbook --version 2>/dev/null | grep -q "v${mdbook_version}\$"; then
  log "installing mdbook ${mdbook_version} (about 2 minutes on 2 idle cores, longer on a busy machine)"
  cargo install mdbook --version "=${mdbook_version}" --locked
fi

# Every package of package-lock.json present at its locked version?
npm_ok() {
  node -e '
    const fs = require("fs");
    const lock = JSON.parse(fs.readFileSync("package-lock.json", "utf8"));
    for (const [dir, meta] of Object.entries(lock.packages || {})) {
      if (!dir) continue;
      const file = dir + "/package.json";
      if (!fs.existsSync(file) || JSON.parse(fs.readFileSync(file, "utf8")).version !== meta.version) process.exit(1);
    }' 2>/dev/null
}
if ! npm_ok; then
  log "installing npm packages"
  npm ci --no-audit --no-fund --loglevel=error
fi

# Python's jsonschema validates the scenario's JSON Schema against every preset (tests/schema.rs).
if ! python3 -c 'import jsonschema, sys; sys.exit(not hasattr(jsonschema, "Draft202012Validator"))' 2>/dev/null; then
  log "installing Python's jsonschema 4.26.0"
  python3 -m pip install --quiet --disable-pip-version-check 'jsonschema==4.26.0'
fi

if [ "${SETUP_SKIP_BROWSER:-0}" != 1 ] && { ! have chromium || ! have chromedriver; }; then
  log "installing Debian's chromium and chromium-driver"
  if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium chromium-driver >/dev/null
fi

cargo fetch --locked >/dev/null
log "ready"
