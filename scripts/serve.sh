#!/usr/bin/env bash
# Serves the built site (www/) on 127.0.0.1 and prints the URL. Options: --port N, --base /sub/.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -f www/pkg/cloe_drone.js ] || { echo "www/pkg is missing: run scripts/build-web.sh first" >&2; exit 1; }
exec node scripts/serve.mjs "$@"
