#!/usr/bin/env bash
# Builds the documentation book (docs/, mdBook) into target/book/ and checks it: every
# internal link and #anchor of the built HTML resolves, links to the playground above the
# book (../?preset=…) point at www/ and a known preset, and nothing is loaded from another
# origin (scripts/check-links.mjs). mdBook is installed by scripts/setup.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
command -v mdbook >/dev/null 2>&1 || { echo "mdbook not found: run bash scripts/setup.sh" >&2; exit 1; }
mdbook build docs
node scripts/check-links.mjs target/book
