#!/usr/bin/env python3
"""θ1 recovery (within 5 % of the new truth and staying) after the payload preset's drop,
per seed, for Case 1 laws: the preset's Gauss–Newton law (with its covariance reset, chosen
on seeds 101–103), the same without the reset, with forgetting (P inflated) or stabilized
forgetting (P⁻¹ decaying toward the prior's; λ = 0.3 1/s was chosen on seeds 101–105), and
the paper's; these are seeds 1–10.
Usage: python3 scripts/payload-recovery.py [CLOE_BINARY]  (default target/release/cloe)"""
import json, subprocess, sys, tempfile, os

cloe = sys.argv[1] if len(sys.argv) > 1 else "target/release/cloe"
base = json.loads(subprocess.run([cloe, "defaults", "--preset", "payload"], capture_output=True, text=True, check=True).stdout)
gn = base["cases"]["physics"]["law"]["gauss_newton"]
variants = [("gauss-newton (preset: covariance reset)", dict(base["cases"]["physics"]["law"]))]
plain = json.loads(json.dumps(base["cases"]["physics"]["law"]))
plain["gauss_newton"].pop("covariance_reset", None)
variants.append(("gauss-newton, no reset", plain))
for lam in [0.2]:
    law = json.loads(json.dumps(plain))
    law["gauss_newton"]["forgetting"] = lam
    variants.append((f"gauss-newton forgetting {lam}/s", law))
for lam in [0.1, 0.3, 0.5]:
    law = json.loads(json.dumps(plain))
    law["gauss_newton"]["stabilized_forgetting"] = lam
    variants.append((f"gauss-newton stabilized forgetting {lam}/s", law))
variants.append(("paper's law (Table I Γ)", {}))
for name, law in variants:
    rec, fin, div = [], [], 0
    for seed in range(1, 11):
        s = json.loads(json.dumps(base))
        s["seed"] = seed
        s["cases"]["physics"]["law"] = law
        s["cases"]["admittance"]["enabled"] = False
        s["cases"]["nested"]["enabled"] = False
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(s, f)
        out = subprocess.run([cloe, "run", "--config", f.name, "--json"], capture_output=True, text=True).stdout
        os.unlink(f.name)
        d = json.loads(out)
        c = d["cases"][0]
        div += c["diverged"]
        p = [p for p in d["tracking"][0]["cases"][0]["params"] if p["theta"] == 1][0]
        rec.append(p["recovery_s"])
        fin.append(c["theta_err_pct"][0])
    ok = [r for r in rec if r is not None]
    worst = "not recovered" if len(ok) < len(rec) else f"{max(ok):.2f} s"
    print(f"{name:40} θ1 recovery per seed 1–10: {['—' if r is None else round(r, 2) for r in rec]}; worst {worst}; "
          f"final |θ̃1| % median {sorted(fin)[5]:.2f}; diverged {div}/10")
# Cases 2/3 of the preset (the covariance reset and the prior's projection box) and without the box.
for name, boxed in [("Cases 2/3, preset (reset, prior box)", True), ("Cases 2/3, reset without the box", False)]:
    rec, fin, div = {2: [], 3: []}, {2: [], 3: []}, {2: 0, 3: 0}
    for seed in range(1, 11):
        s = json.loads(json.dumps(base))
        s["seed"] = seed
        s["cases"]["physics"]["enabled"] = False
        if not boxed:
            for k in ("admittance", "nested"):
                s["cases"][k]["law"].pop("projection", None)
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(s, f)
        d = json.loads(subprocess.run([cloe, "run", "--config", f.name, "--json"], capture_output=True, text=True).stdout)
        os.unlink(f.name)
        for i, c in enumerate(d["cases"]):
            n = c["case"]
            div[n] += c["diverged"]
            p = [p for p in d["tracking"][0]["cases"][i]["params"] if p["theta"] == 1][0]
            rec[n].append(p["recovery_s"])
            fin[n].append(c["theta_err_pct"][0])
    for n in (2, 3):
        ok = [r for r in rec[n] if r is not None]
        worst = "not recovered" if len(ok) < len(rec[n]) else f"{max(ok):.2f} s"
        print(f"{name + f' — Case {n}':40} θ1 recovery per seed 1–10: {['—' if r is None else round(r, 2) for r in rec[n]]}; worst {worst}; "
              f"final |θ̃1| % median {sorted(fin[n])[5]:.2f}; diverged {div[n]}/10")
