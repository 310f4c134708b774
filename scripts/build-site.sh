#!/usr/bin/env bash
# Builds the hostable site into site/: the playground at its root (the page, its modules, the
# WebAssembly package, uPlot) and the book under site/docs/. Every URL inside is relative, so
# the folder works served at any path (tested under /cloe-drone/ by tests/js/site.test.mjs)
# and makes no request outside its origin. www/test-hook.js, the end-to-end tests' window
# into the page, is left out.
#   --skip-builds   copy what scripts/build-web.sh and scripts/build-book.sh last built
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" != "--skip-builds" ]; then
  bash scripts/build-web.sh
  bash scripts/build-book.sh
fi
[ -f www/pkg/cloe_drone_bg.wasm ] || { echo "www/pkg is missing: run scripts/build-web.sh" >&2; exit 1; }
[ -f target/book/index.html ] || { echo "target/book is missing: run scripts/build-book.sh" >&2; exit 1; }
rm -rf site
mkdir -p site/pkg site/vendor
for f in www/*.html www/*.js www/*.css; do
  [ "$(basename "$f")" = test-hook.js ] && continue
  cp "$f" site/
done
cp www/pkg/cloe_drone.js www/pkg/cloe_drone_bg.wasm site/pkg/
cp www/vendor/* site/vendor/
cp -r target/book site/docs
echo "built site/ ($(du -sk site | cut -f1) KiB: the playground, the book in site/docs/)" >&2
