#!/usr/bin/env bash
# Builds the WebAssembly package (release) into www/pkg and copies uPlot into www/vendor.
# The site is then the folder www/: static files, relative URLs only.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
# --mode no-install: use the wasm-bindgen on PATH (installed by setup.sh), never download.
wasm-pack build --release --target web --out-dir www/pkg --out-name cloe_drone --mode no-install --no-pack . >&2
mkdir -p www/vendor
cp node_modules/uplot/dist/uPlot.esm.js node_modules/uplot/dist/uPlot.min.css www/vendor/
echo "built www/ ($(du -k www/pkg/cloe_drone_bg.wasm | cut -f1) KiB of wasm)" >&2
