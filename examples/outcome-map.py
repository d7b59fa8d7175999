"""Submit the example sweep, wait for it, plot its outcome map and read one run's result.

    pip install './clients/python[examples]'       # the client and matplotlib
    cargo run --release -- serve                     # the service, in another terminal
    python examples/outcome-map.py                   # writes outcome-map.png

The sweep is api/examples/sweep.json (3 x 3 points over impact speed v and impact parameter
b at 1000 particles per body, 0.05 s after contact: about 20 s on two cores). Options:
--url, --token (or ACCRETE_URL / ACCRETE_TOKEN), --sweep FILE, --out PNG.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib

import matplotlib

matplotlib.use("Agg")  # write a file; in a notebook, plots show inline instead
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from accrete_client import Client  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[1]


def plot_outcome_map(df, x, y, title, vocabulary, path=None):
    """One coloured cell per grid point (its outcome class), labelled with Q, and marked
    where the outcome had not settled by the end of the run. Colours, legend text and axis
    labels are the service's (``Client.vocabulary()``), as its own figures draw them."""
    styles = {s["key"]: s for s in vocabulary["classes"]}
    fallback = vocabulary["fallback"]
    axis_labels = {a["name"]: a["axis_label"] for a in vocabulary["axes"]}
    xs = sorted(df[x].unique())
    ys = sorted(df[y].unique())
    # Classes present, in the palette's (legend) order; an unknown class goes last.
    order = list(styles)
    classes = sorted(df["class"].dropna().unique(), key=lambda c: (order.index(c) if c in styles else len(order), c))
    colours = [styles[c]["colour"] if c in styles else fallback[sum(c.encode()) % len(fallback)] for c in classes]
    index = {c: k for k, c in enumerate(classes)}
    grid = [[float("nan")] * len(xs) for _ in ys]
    fig, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    for row in df.to_dict("records"):
        i, j = ys.index(row[y]), xs.index(row[x])
        if isinstance(row["class"], str):
            grid[i][j] = index[row["class"]]
            label = f"Q = {row['q']:.2f}"
            if str(row.get("settled")).lower() == "false":
                label += "\nnot settled"  # the run ended before the outcome was final
        else:
            label = row["state"]  # not (yet) succeeded
        ax.text(j, i, label, ha="center", va="center", fontsize=9,
                bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.7, "linewidth": 0})
    ax.imshow(grid, origin="lower", cmap=ListedColormap(colours or ["#ffffff"]), vmin=-0.5,
              vmax=max(len(classes), 1) - 0.5, aspect="auto")
    ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
    ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
    # White lines between the cells, so that neighbours of one class stay distinct.
    ax.set_xticks([j - 0.5 for j in range(1, len(xs))], minor=True)
    ax.set_yticks([i - 0.5 for i in range(1, len(ys))], minor=True)
    ax.grid(which="minor", color="white", linewidth=2)
    ax.tick_params(which="minor", length=0)
    ax.set_xlabel(axis_labels.get(x, x))
    ax.set_ylabel(axis_labels.get(y, y))
    ax.set_title(title)
    legend = [styles[k]["label"] if k in styles else k.replace("_", " ") for k in classes]
    ax.legend(handles=[Patch(color=c, label=t) for t, c in zip(legend, colours)],
              loc="upper left", bbox_to_anchor=(1.01, 1.0), title="outcome")
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", default=os.environ.get("ACCRETE_URL", "http://127.0.0.1:8080"))
    parser.add_argument("--token", default=os.environ.get("ACCRETE_TOKEN"))
    parser.add_argument("--sweep", default=str(REPO / "api" / "examples" / "sweep.json"))
    parser.add_argument("--out", default="outcome-map.png")
    args = parser.parse_args()

    sweep = json.loads(pathlib.Path(args.sweep).read_text())
    with Client(args.url, token=args.token) as client:
        # The key makes a re-run of this script reuse the sweep instead of submitting it twice.
        sub = client.submit(sweep, idempotency_key=f"example-{pathlib.Path(args.sweep).name}")
        print(f"sweep {sub['id']}: {sub['runs']} runs ({'already submitted' if sub['replayed'] else 'submitted'})")
        final = client.wait(sub["id"])
        print(f"sweep {sub['id']}: {final['status']}, counts {final['counts']}")

        x, y = (a["name"] for a in final["axes"][:2])
        df = client.outcomes(sub["id"], x=x, y=y)
        print(df.to_string(index=False))
        plot_outcome_map(df, x, y, sweep.get("name", f"sweep {sub['id']}"), client.vocabulary(), args.out)
        print(f"outcome map written to {args.out}")

        # One run's full result: the outcome with its evidence, fragments and diagnostics.
        run = client.run(int(df["run_id"].iloc[-1]))
        result = run["result"] or {}
        print(f"run {run['id']} at {run['params']}: {run['state']}")
        if result:
            print(f"  class {result['class']}, Q = {result['q']:.4f}, fragments {result['fragment_count']}, "
                  f"largest remnant {result['largest_remnant_mass_fraction']:.3f} of the mass")
            print("  outcome:", json.dumps(result.get("outcome"), indent=None)[:400])


if __name__ == "__main__":
    main()
