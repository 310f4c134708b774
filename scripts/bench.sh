#!/usr/bin/env bash
# Runs the native (cloe bench) and WebAssembly-in-Node (scripts/bench-wasm.mjs) benchmarks in
# one go and prints, per configuration, native ns/step, wasm ns/step and the ratio
# wasm/native. The two alternate round by round (each round: one warm-up and one timed run
# per configuration and side), so that both see the same machine load; the ratio reported is
# the median of the per-round ratios. Absolute times drift on a shared machine; compare
# ratios. The column "× case1" is each configuration's native ns/step over the paper law's
# Case 1 (with its drone) in the same round, the median over rounds (with --only, when
# case1 is among the configurations).
# --markdown prints the table of the documentation's performance chapter (with the machine,
# the date and this command).
# Usage: scripts/bench.sh [--rounds N] [--json | --markdown] [--only case1,gn,...]
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
rounds=7
json=0
only=()
only_list=""
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds="$2"; shift 2 ;;
    --json) json=1; shift ;;
    --markdown) json=2; shift ;;
    --only) only=(--only "$2"); only_list="$2"; shift 2 ;;
    *) echo "bench.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
cargo build --release --locked --bin cloe >&2
[ -f www/pkg/cloe_drone_bg.wasm ] || bash scripts/build-web.sh
out=$(mktemp -d)
for r in $(seq 1 "$rounds"); do
  ./target/release/cloe bench --json --reps 1 "${only[@]}" > "$out/native-$r.json"
  node scripts/bench-wasm.mjs --json --reps 1 "${only[@]}" > "$out/wasm-$r.json"
  echo "round $r/$rounds done" >&2
done
OUT="$out" ROUNDS="$rounds" JSON="$json" ONLY="$only_list" node --input-type=module -e '
import fs from "node:fs";
import os from "node:os";
const dir = process.env.OUT, rounds = Number(process.env.ROUNDS);
const load = (side, r) => JSON.parse(fs.readFileSync(`${dir}/${side}-${r}.json`, "utf8"));
const med = (xs) => { const s = xs.slice().sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; };
const configs = load("native", 1).map((c) => c.config);
const rows = configs.map((config) => {
  const n = [], w = [], ratio = [], vsCase1 = [];
  let cases = 0, bytes = 0, steps = 0;
  for (let r = 1; r <= rounds; r++) {
    const a = load("native", r).find((x) => x.config === config);
    const b = load("wasm", r).find((x) => x.config === config);
    n.push(a.ns_per_step); w.push(b.ns_per_step); ratio.push(b.ns_per_step / a.ns_per_step);
    const c1 = load("native", r).find((x) => x.config === "case1");
    if (c1) vsCase1.push(a.ns_per_step / c1.ns_per_step);
    cases = a.cases; bytes = a.history_bytes; steps = a.steps;
  }
  return { config, cases, steps, native_ns_per_step: med(n), native_ns_min: Math.min(...n), native_ns_max: Math.max(...n),
    wasm_ns_per_step: med(w), wasm_ns_min: Math.min(...w), wasm_ns_max: Math.max(...w), ratio_median: med(ratio),
    vs_case1: vsCase1.length ? med(vsCase1) : null,
    native_run_s: (med(n) * steps) / 1e9, wasm_run_s: (med(w) * steps) / 1e9, history_bytes: bytes, rounds };
});
const meta = { machine: `${os.cpus()[0]?.model ?? "unknown CPU"}, ${os.cpus().length} cores`, node: process.version, date: new Date().toISOString() };
if (process.env.JSON === "1") { console.log(JSON.stringify({ meta, rows }, null, 2)); process.exit(0); }
if (process.env.JSON === "2") {
  const only = process.env.ONLY ? ` --only ${process.env.ONLY}` : "";
  console.log(`\`bash scripts/bench.sh --rounds ${rounds}${only} --markdown\`, ${meta.date.slice(0, 10)}, ${meta.machine}, Node ${meta.node}; medians of ${rounds} alternating rounds, ratios per round:\n`);
  console.log("| config | native ns/step | × Case 1, paper law | wasm ns/step | wasm/native |");
  console.log("|---|---|---|---|---|");
  for (const r of rows) {
    const x = r.vs_case1 === null ? "–" : r.vs_case1.toFixed(2);
    console.log(`| \`${r.config}\` | ${r.native_ns_per_step.toFixed(0)} | ${x} | ${r.wasm_ns_per_step.toFixed(0)} | ${r.ratio_median.toFixed(2)} |`);
  }
  process.exit(0);
}
console.log(`cloe-drone step throughput, default scenario (100 s at dt = 1 ms, history every 20 steps); median of ${rounds} alternating rounds`);
console.log(`machine: ${meta.machine}; node ${meta.node}; ${meta.date}`);
console.log("config cases  native ns/step (min–max)   wasm ns/step (min–max)  wasm/native  × case1  native run s  wasm run s  ns/(case·step)  history MB");
for (const r of rows) {
  console.log([r.config.padEnd(6), String(r.cases).padStart(5),
    `${r.native_ns_per_step.toFixed(0)} (${r.native_ns_min.toFixed(0)}–${r.native_ns_max.toFixed(0)})`.padStart(25),
    `${r.wasm_ns_per_step.toFixed(0)} (${r.wasm_ns_min.toFixed(0)}–${r.wasm_ns_max.toFixed(0)})`.padStart(24),
    r.ratio_median.toFixed(2).padStart(12), (r.vs_case1 === null ? "–" : r.vs_case1.toFixed(2)).padStart(8), r.native_run_s.toFixed(3).padStart(13), r.wasm_run_s.toFixed(3).padStart(11),
    (r.native_ns_per_step / r.cases).toFixed(0).padStart(15), (r.history_bytes / 1e6).toFixed(2).padStart(11)].join(" "));
}'
rm -rf "$out"
