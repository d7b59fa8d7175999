"""Markdown table rows from run directories (result.json or failure.json), for docs/fidelity.md.

usage: python3 docs/fidelity/summarise.py LABEL RUN_DIR...
"""
import json
import os
import sys

RHO0 = 100.0


def row(label, d):
    name = os.path.basename(d.rstrip("/"))
    try:
        r = json.load(open(os.path.join(d, "result.json")))
    except OSError:
        try:
            f = json.load(open(os.path.join(d, "failure.json")))
            return f"| {label} | {name} | failed: {f['kind']} at t = {f.get('diagnostics', {}).get('time', float('nan')):.3f} s | | | | | | | | |"
        except OSError:
            return f"| {label} | {name} | (not run) | | | | | | | | |"
    o, e = r["outcome"], r["outcome"]["evidence"]
    rem = r["remnants"][:2]
    dens = " / ".join(f"{x['mean_density'] / RHO0:.2f}" for x in rem)
    axes = " / ".join(f"{x['axis_ratios'][0]:.2f}, {x['axis_ratios'][1]:.2f}" for x in rem)
    spins = []
    for x in rem:
        match = [f for f in r["fragments"] if f["particles"] == x["particles"] and abs(f["mass"] - x["mass"]) < 1e-9]
        if match and match[0]["spin_period"] and match[0]["spin_period"] < 1e3:
            spins.append(f"{match[0]['spin_period']:.2f}")
        else:
            spins.append("–")
    probe = e.get("contact_probe")
    probe_s = f"{probe['separation_speed']:.2f}/{probe['pull_speed']:.2f}" if probe else "–"
    forces = [s["interface_force"] for s in r.get("motion_history", []) if s.get("interface_force") is not None]
    tension = max(forces) if forces else 0.0
    settled = {True: "yes", False: "**no**", None: "?"}[o.get("settled")]
    cls = f"{o['class']} / {o['sub_label']}"
    return (f"| {label} | {name} | {cls} | {settled} | {r['q']:.2e} | {e['largest_fraction']:.2f} / {e['second_fraction']:.2f} "
            f"| {dens} | {axes} | {' / '.join(spins)} | {probe_s} | {tension / 1000:.1f} |")


print("| variant | run | class / sub-label | settled | Q | M₁/M / M₂/M | ρ/ρ₀ (remnants 1 / 2) | axis ratios b/a, c/a | spin period [s] | pull: sep./pull [m/s] | max interface tension [kN] |")
print("|---|---|---|---|---:|---|---|---|---|---|---:|")
for d in sys.argv[2:]:
    print(row(sys.argv[1], d))
