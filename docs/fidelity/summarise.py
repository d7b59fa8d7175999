"""Markdown table rows from run directories (result.json or failure.json), for docs/fidelity.md.

usage: python3 docs/fidelity/summarise.py LABEL RUN_DIR...

The last columns are the shape of the union of the two bodies' main parts (waist depth in
lattice spacings, one body below 1; the larger interpenetration of the two parts) and, for
the seven calibration runs, whether the run matches the study by the criteria of
docs/fidelity.md §1 (class family, Q bound, and at b = 0.8 and 1.2 m the half-sphere
remnants), with what failed.
"""
import json
import os
import sys

RHO0 = 100.0

# Calibration runs: (allowed classes, Q test, needs half-sphere remnants).
CALIBRATION = {
    "study-v20-b0": ({"at_rest_without_sticking"}, lambda q: q < 0.003, False),
    "study-v20-b0.2": ({"at_rest_without_sticking", "bouncing"}, lambda q: q < 0.1, False),
    "study-v20-b0.4": ({"at_rest_without_sticking", "bouncing", "fragmentation"}, lambda q: q < 0.1, False),
    "study-v20-b0.8": ({"fragmentation"}, lambda q: q > 0.2, True),
    "study-v20-b1.2": ({"fragmentation"}, lambda q: q > 0.5, True),
    "study-v10-s600-t6000": ({"at_rest_without_sticking"}, lambda q: True, False),
    "study-v10-s600-t600": ({"sticking", "fragmentation"}, lambda q: True, False),
}


def verdict(name, r):
    """'✓' or '✗ what failed' for a calibration run, '' for any other."""
    if name not in CALIBRATION:
        return ""
    classes, q_ok, halves = CALIBRATION[name]
    o, e, rem = r["outcome"], r["outcome"]["evidence"], r["remnants"][:2]
    failed = []
    if o["class"] not in classes:
        failed.append("class")
    if not q_ok(r["q"]):
        failed.append("Q")
    if name == "study-v10-s600-t600" and e["largest_fraction"] >= 0.97:
        failed.append("M₁/M ≥ 0.97")
    if name == "study-v20-b0" and not (len(rem) == 2 and all(x["axis_ratios"][1] < 0.7 for x in rem)):
        failed.append("discs")
    if halves and not (len(rem) == 2 and all(0.15 <= x["mass_fraction"] <= 0.45 and x["mean_density"] < 1.2 * RHO0 for x in rem)):
        failed.append("half-spheres")
    return "✓" if not failed else "✗ " + ", ".join(failed)


def row(label, d):
    name = os.path.basename(d.rstrip("/"))
    try:
        r = json.load(open(os.path.join(d, "result.json")))
    except OSError:
        try:
            f = json.load(open(os.path.join(d, "failure.json")))
            return f"| {label} | {name} | failed: {f['kind']} at t = {f.get('diagnostics', {}).get('time', float('nan')):.3f} s | | | | | | | | | | |"
        except OSError:
            return f"| {label} | {name} | (not run) | | | | | | | | | | |"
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
    shape = e.get("shape")
    shape_s = f"{shape['waist_depth_spacings']:.1f} / {100 * max(shape['interpenetration']):.0f} %" if shape else "–"
    return (f"| {label} | {name} | {cls} | {settled} | {r['q']:.2e} | {e['largest_fraction']:.2f} / {e['second_fraction']:.2f} "
            f"| {dens} | {axes} | {' / '.join(spins)} | {probe_s} | {tension / 1000:.1f} | {shape_s} | {verdict(name, r)} |")


print("| variant | run | class / sub-label | settled | Q | M₁/M / M₂/M | ρ/ρ₀ (remnants 1 / 2) | axis ratios b/a, c/a | spin period [s] | pull: sep./pull [m/s] | max interface tension [kN] | waist [d] / interpen. | matches |")
print("|---|---|---|---|---:|---|---|---|---|---|---:|---|---|")
for d in sys.argv[2:]:
    print(row(sys.argv[1], d))
