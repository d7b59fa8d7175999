"""The series-1 Q bounds (docs/model.md §6) per variant: one markdown row per run folder.

usage: python3 docs/fidelity/q_bounds.py LABEL:RUNS_DIR ...   (RUNS_DIR/study-v20-b*/result.json)
"""
import json
import os
import sys

BOUNDS = [("study-v20-b0", "<", 0.003), ("study-v20-b0.2", "<", 0.1), ("study-v20-b0.4", "<", 0.1),
          ("study-v20-b0.8", ">", 0.2), ("study-v20-b1.2", ">", 0.5)]

for arg in sys.argv[1:]:
    label, runs = arg.split(":", 1)
    cells, met, ran = [], 0, 0
    for name, op, bound in BOUNDS:
        try:
            q = json.load(open(os.path.join(runs, name, "result.json")))["q"]
        except OSError:
            cells.append("–")
            continue
        ran += 1
        ok = q < bound if op == "<" else q > bound
        met += ok
        cells.append(f"{q:.2e}" + ("" if ok else " ✗"))
    print(f"| {label} | " + " | ".join(cells) + f" | {met} of {ran} |")
