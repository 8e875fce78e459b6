#!/usr/bin/env python3
"""Checks the claims of docs/method.md against the experiment CSVs in this folder.

    python3 docs/results/check_claims.py [folder]
"""
import csv
import os
import sys

folder = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))


def load(name):
    with open(os.path.join(folder, name + ".csv")) as f:
        return list(csv.DictReader(f))


ok = True
for name in ["noise", "poses", "intrinsics", "marker-noise"]:
    rows = load(name)
    for x in sorted({float(r["x"]) for r in rows}):
        g = {r["estimator"]: r for r in rows if float(r["x"]) == x}
        for m in ["mle", "mle-auto"]:
            for p in ["paper-nm", "paper-lm"]:
                d = float(g[m]["f_mae"]) - float(g[p]["f_mae"])
                se = (float(g[m]["f_mae_se"]) ** 2 + float(g[p]["f_mae_se"]) ** 2) ** 0.5
                if d > 2 * se:
                    ok = False
                    print(f"{name} x={x}: {m} worse than {p} in f by {d:.1f} px (> 2 MC s.e. {se:.1f})")
print("mle at least as accurate as paper for f in every setting:", ok)

for r in load("noise"):
    if float(r["x"]) <= 0.2 and r["estimator"] in ("mle", "mle-auto"):
        print(f"noise sigma={r['x']} {r['estimator']}: f MAE / CRLB-MAE = {float(r['f_mae']) / float(r['crlb_mae_f']):.3f}, "
              f"RMS / sqrt(CRLB) = {float(r['f_rms']) / float(r['crlb_sd_f']):.3f}, "
              f"v0 MAE / CRLB-MAE = {float(r['v0_mae']) / float(r['crlb_mae_v0']):.3f}")

for est in ("mle", "paper-lm"):
    fr = [float(r["f_mae"]) / float(r["crlb_mae_f"]) for r in load("marker-noise") if r["estimator"] == est]
    vr = [float(r["v0_mae"]) / float(r["crlb_mae_v0"]) for r in load("marker-noise") if r["estimator"] == est]
    print(f"marker-noise {est}: f MAE / CRLB-MAE in [{min(fr):.2f}, {max(fr):.2f}], v0 in [{min(vr):.2f}, {max(vr):.2f}]")
