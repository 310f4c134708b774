#!/usr/bin/env python3
"""Intent-change alarm over seeds: detection of the `intent` preset's reference switch and
false alarms per hour of nominal flight (the same scenario without the switch, horizon
NOMINAL_S), through `cloe sweep`.
Usage: python3 scripts/intent-alarm.py [FIRST_SEED] [SEEDS] [NOMINAL_S]  (default 1 20 600)"""
import json, subprocess, sys, tempfile, os

cloe = os.environ.get("CLOE", "target/release/cloe")
first, n, nominal_s = (int(a) for a in (sys.argv[1:] + ["1", "20", "600"][len(sys.argv) - 1:]))
base = json.loads(subprocess.run([cloe, "defaults", "--preset", "intent"], capture_output=True, text=True, check=True).stdout)


def sweep(s):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(s, f)
    out = subprocess.run([cloe, "sweep", "--config", f.name, "--seeds", str(n), "--first", str(first), "--json"],
                         capture_output=True, text=True, check=True).stdout
    os.unlink(f.name)
    return {c["case"]: c["alarm"] for c in json.loads(out)["cases"]}


switch = sweep(dict(base, record_every=1000))
nominal = dict(base, horizon=nominal_s, record_every=1000)
nominal["reference"] = {k: v for k, v in base["reference"].items() if k != "switch"}
nom = sweep(nominal)
print(f"seeds {first}–{first + n - 1}; alarm settings {base['alarm']}")
for case in switch:
    a, b = switch[case], nom[case]
    worst = a["delay_worst_s"]
    print(f"Case {case}: switch detected {a['detected']}/{a['switch_seeds']}, within 1 s {a['detected_within_1s']}"
          f" ({100 * a['detected_within_1s'] / a['switch_seeds']:.0f} %), delay mean {a['delay_mean_s']:.3f} s,"
          f" worst {worst[0]:.3f} s (seed {worst[1]}); false alarms before the switch {a['false_alarms']} in"
          f" {a['monitored_h']:.3f} h; nominal flight ({nominal_s} s): {b['false_alarms']} false alarms in"
          f" {b['monitored_h']:.2f} h = {b['false_alarms_per_h']:.2f}/h")
