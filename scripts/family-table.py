#!/usr/bin/env python3
"""Prints the book's family tables from `cloe family --crlb --json` output.

Usage: cloe family --preset robust --drones 20 --seed 1 --seeds 3 --crlb --json > F.json
       python3 scripts/family-table.py F.json
       python3 scripts/family-table.py --refined F.json   (F from `... --crlb --refine --json`)

One row per CLOE case: the diverged runs, then per parameter median / worst |θ̃| % (θ8 in
absolute units ×100, its truth being near 0) and, in brackets, the median, mean and worst
|θ̃|/σ with σ the run's Cramér–Rao bound for the case's sensors; then the number of runs whose
every bound is below 5 % (θ8: below 0.05 absolute). Under the table: the largest roll/pitch,
the diverged drones, the runs the diagnostics flag, the runs where the stability projection
acted, and the worst second-half noise attenuation per case. These are the recursive pass's
statistics; with --refine the refined ones are in each case's `refined` object of the JSON.

With --refined: the refine chapter's table instead, one row per CLOE case and pass (recursive,
refined), each cell the median / mean / worst |θ̃|/σ over the runs whose bound is below 5 %
(`efficiency_determined`, θ8: below 0.05 absolute; – where no run's is).

With --flags: per CLOE case and pass (recursive; refined with --refine), the runs whose error
on some θ_k exceeds 4 × its limit (the larger of the run's bound σ_k and the σ_k the pass
states: the law's `theta_sd`, the fit's `refined_sd`), how many of those the diagnostics
flag, and how many runs within the limit they flag (false alarms). Needs --crlb.
"""
import json
import sys


def theta_of(drone):
    m, a, ixx, iyy, izz = drone["mass"], drone["drag"], drone["ixx"], drone["iyy"], drone["izz"]
    return [1 / m, a / m, 1 / ixx, 1 / iyy, 1 / izz, (iyy - izz) / ixx, (izz - ixx) / iyy,
            (ixx - iyy) / izz, drone["g"]]


def theta8(drone):
    return theta_of(drone)[7]


def fmt_pct(v):
    if v >= 10:
        return f"{v:.0f}"
    if v >= 1:
        return f"{v:.2f}"
    return f"{v:.2g}" if v < 0.01 else f"{v:.3f}".rstrip("0").rstrip(".")


def refined_table(d):
    def cells(stats):
        eff = stats.get("efficiency_determined") or stats["efficiency"]
        return " | ".join(
            "–" if e is None or e["mean"] is None
            else f"{e['median']:.2f} / {e['mean']:.2f} / {e['worst']:.2f}" for e in eff)
    print("| case | pass | " + " | ".join(f"θ{k + 1}" for k in range(9)) + " |")
    print("|---" * 11 + "|")
    for c in d["cases"][:3]:
        print(f"| {c['case']} | recursive | {cells(c)} |")
        print(f"| {c['case']} | **refined** | {cells(c['refined'])} |")


def flags_table(d):
    """Per CLOE case and pass: the runs whose error on some θ_k exceeds 4 × its limit (the
    larger of the bound σ_k and the σ_k the pass states: the law's `theta_sd`, the fit's
    `refined_sd`), how many of those the diagnostics flag, and how many runs within that limit
    they flag."""
    members = {m["index"]: m for m in d["members"]}
    print("| case | pass | runs | off by > 4 × the limit | of them flagged | flagged within it |")
    print("|---|---|---|---|---|---|")
    for ci, c in enumerate(d["cases"][:3]):
        passes = [("recursive", c["flagged"], "theta_hat", "theta_sd")]
        if c.get("refined", {}).get("flagged") is not None:
            passes.append(("refined", c["refined"]["flagged"], "refined_theta_hat", "refined_sd"))
        for name, flagged, est_key, sd_key in passes:
            flagged = {tuple(f) for f in flagged}
            n = off = off_flagged = ok_flagged = 0
            for r in d["runs"]:
                rc = r["cases"][ci]
                if rc["diverged"] or rc.get(est_key) is None or rc.get("crlb_pct") is None:
                    continue
                n += 1
                truth = theta_of(members[r["member"]]["drone"])
                bad = False
                for k in range(9):
                    b = rc["crlb_pct"][k]
                    if b is None:
                        continue
                    limit = b / 100 * (abs(truth[k]) if truth[k] != 0 else 1)
                    if rc.get(sd_key) and rc[sd_key][k] is not None:
                        limit = max(limit, rc[sd_key][k])
                    bad |= abs(rc[est_key][k] - truth[k]) > 4 * limit
                is_flagged = (r["member"], r["seed"]) in flagged
                off += bad
                off_flagged += bad and is_flagged
                ok_flagged += (not bad) and is_flagged
            print(f"| {c['case']} | {name} | {n} | {off} | {off_flagged} | {ok_flagged} |")


def main():
    if sys.argv[1] == "--refined":
        refined_table(json.load(open(sys.argv[2])))
        return
    if sys.argv[1] == "--flags":
        flags_table(json.load(open(sys.argv[2])))
        return
    d = json.load(open(sys.argv[1]))
    members = {m["index"]: m for m in d["members"]}
    runs = d["runs"]
    print("| | diverged runs | " + " | ".join(
        "θ8 (100 × abs.)" if k == 7 else f"θ{k + 1}" for k in range(9)) + " | every bound < 5 % |")
    print("|---" * 12 + "|")
    notes = []
    for ci, c in enumerate(d["cases"][:3]):
        stats = c
        div = [(r["member"], r["seed"]) for r in runs if r["cases"][ci]["diverged"]]
        cells = []
        for k in range(9):
            errs = []
            for r in runs:
                rc = r["cases"][ci]
                if rc["diverged"]:
                    continue
                e = rc["theta_err_pct"][k]
                if k == 7:
                    e = e * abs(theta8(members[r["member"]]["drone"]))
                errs.append(e)
            errs.sort()
            n = len(errs)
            med = errs[n // 2] if n % 2 else 0.5 * (errs[n // 2 - 1] + errs[n // 2])
            eff = stats["efficiency"][k]
            sig = "no bound" if eff is None else (
                f"{eff['median']:.2f} σ; {eff['mean']:.2f}; {eff['worst']:.2f} σ")
            cells.append(f"{fmt_pct(med)} / {fmt_pct(errs[-1])} ({sig})")
        bounded = total = 0
        for r in runs:
            rc = r["cases"][ci]
            b = rc.get("crlb_pct")
            if b is None:
                continue
            total += 1
            t8 = abs(theta8(members[r["member"]]["drone"]))
            bounded += all(
                v is not None and (v * t8 / 100 < 0.05 if k == 7 else v < 5)
                for k, v in enumerate(b))
        dv = f"**{len(div)}**" + (": " + ", ".join(f"({m}, {s})" for m, s in div) if div else "")
        print(f"| Case {c['case']} | {dv} | " + " | ".join(cells) + f" | {bounded} / {total} |")
        late = c["noise_attenuation_late"]
        worst = max((s["worst"], i) for i, s in enumerate(late) if s is not None)
        notes.append(
            f"Case {c['case']}: flagged {len(c['flagged'])} / {len(runs)}; stability projection "
            f"acted in {len(c.get('stability_projected', []))} runs; worst second-half "
            f"attenuation {worst[0]:.3g} (coordinate {'x y z φ θ ψ'.split()[worst[1]]})")
    print()
    print(f"largest roll/pitch {d['peak_roll_pitch_deg']:.1f}°; drones diverged: {d['drone_diverged']}")
    for n in notes:
        print(n)


if __name__ == "__main__":
    main()
