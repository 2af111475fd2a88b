#!/usr/bin/env python3
"""Prints the fitted rates of a vision measurement calibration file as Markdown tables.

Usage: python3 scripts/calibration_table.py assets/calibration/vision-measurement.json
"""
import json
import math
import sys

model = json.load(open(sys.argv[1]))
edges = model["range_edges_m"]
hs_names = ["Hs < 0.1", "0.1–0.3", "≥ 0.3"]
bins = [f"{a:g}–{b:g} m" for a, b in zip(edges, edges[1:])]
bins[0] = f"< {edges[1]:g} m"

print("Detection probability `p_detect` per range bin (hits / frames in brackets; — no frames):\n")
print("| sensor | source | sun | Hs (m) | " + " | ".join(bins) + " | p_false (false / frames) |")
print("|" + "---|" * (5 + len(bins)))
for t in model["tables"]:
    cells = []
    for b in t["bins"]:
        cells.append("—" if b["frames"] == 0 else f"{b['p_detect']:.2f} ({b['hits']}/{b['frames']})")
    ff = t["false_finds"]
    print(
        f"| {t['sensor']} | {t['source']} | {t['sun']} | {hs_names[t['hs_class']]} | "
        + " | ".join(cells)
        + f" | {ff['p_false']:.3f} ({ff['false_finds']}/{ff['frames']}) |"
    )

print("\nPosition error of a hit, pooled over sun and Hs: σ per axis `e_x / e_y` (normalised "
      "upright units; × 240 and × 320 for upright pixels), weighted by hits:\n")
print("| sensor | source | " + " | ".join(bins) + " |")
print("|" + "---|" * (2 + len(bins)))
for sensor in ["Rgb", "Ir"]:
    for source in ["threshold", "detector"]:
        ts = [t for t in model["tables"] if t["sensor"] == sensor and t["source"] == source]
        cells = []
        for j in range(len(bins)):
            n = sum(t["bins"][j]["hits"] for t in ts)
            if n == 0:
                cells.append("—")
                continue
            var = [sum(t["bins"][j]["hits"] * t["bins"][j]["sigma"][i] ** 2 for t in ts) / n for i in range(2)]
            cells.append(f"{math.sqrt(var[0]):.4f} / {math.sqrt(var[1]):.4f}")
        print(f"| {sensor} | {source} | " + " | ".join(cells) + " |")

print("\nMemory of a cap's hits and misses per table: pairs of consecutive frames with the cap "
      "findable in both (mean spacing), the correlation of their outcomes less the bins' "
      "`p_detect`, and the correlation time `memory_s` (0: taken as independent), with the "
      "correlation it gives draws 0.1 s apart:\n")
print("| sensor | source | sun | Hs (m) | pairs (mean dt s) | correlation | memory_s | ρ at 0.1 s |")
print("|---|---|---|---|---|---|---|---|")
for t in model["tables"]:
    m = t["memory"]
    rho = math.exp(-0.1 / m["memory_s"]) if m["memory_s"] > 0 else 0.0
    print(
        f"| {t['sensor']} | {t['source']} | {t['sun']} | {hs_names[t['hs_class']]} | "
        f"{m['pairs']} ({m['mean_dt_s']:.2f}) | {m['correlation']:.3f} | {m['memory_s']:.2f} | {rho:.2f} |"
    )
