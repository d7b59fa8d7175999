#!/usr/bin/env bash
# The peer benchmark: PySPH 1.0b2 and accrete on the same elastic two-sphere work, one after
# the other. Everything PySPH needs stays under $ROOT (default: a new temporary folder).
#   bash crates/bench/peer/run.sh
#   PARTICLES=11500 STEPS=100 THREADS=1 ROOT=/tmp/peer bash crates/bench/peer/run.sh
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
REPO=$(cd "$HERE/../../.." && pwd)
ROOT=${ROOT:-$(mktemp -d)}
PARTICLES=${PARTICLES:-4000}
STEPS=${STEPS:-200}
THREADS=${THREADS:-2}
ACCRETE=${ACCRETE:-$REPO/target/release/accrete}
export HOME=$ROOT/home            # PySPH keeps its compiled extensions under $HOME
mkdir -p "$HOME"

if ! "$ROOT/venv/bin/python" -c "import pysph" 2>/dev/null; then
  python3 -m venv "$ROOT/venv"
  "$ROOT/venv/bin/pip" install -q -U pip setuptools wheel
  # PySPH is only on PyPI as a pre-release (a ~3 min Cython build); numpy 2.4 breaks it.
  "$ROOT/venv/bin/pip" install -q --pre "pysph==1.0b2" "numpy>=2.0,<2.4"
fi
PY=$ROOT/venv/bin/python
echo "host: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores"

# Compile PySPH's generated code once (not timed).
OMP_NUM_THREADS=$THREADS "$PY" "$HERE/pysph_two_spheres.py" --particles 300 --steps 2 --openmp \
  --out "$ROOT/warm" > "$ROOT/warm.log" 2>&1

OMP_NUM_THREADS=$THREADS "$PY" "$HERE/pysph_two_spheres.py" --particles "$PARTICLES" --steps "$STEPS" \
  --openmp --summary "$ROOT/pysph.json" --out "$ROOT/pysph" > "$ROOT/pysph.log" 2>&1
sed "s/^particles = 4000/particles = $PARTICLES/" "$HERE/elastic-4000.toml" > "$ROOT/accrete.toml"
"$ACCRETE" run "$ROOT/accrete.toml" --threads "$THREADS" --snapshot-every 0 -q --overwrite --out "$ROOT/accrete"

"$PY" - "$ROOT" <<'PY'
import json, sys
root = sys.argv[1]
p = json.load(open(f"{root}/pysph.json"))
a = json.load(open(f"{root}/accrete/result.json"))["diagnostics"]
print("| code | particles | steps | wall [s] | particle-steps/s |")
print("|---|---:|---:|---:|---:|")
print(f"| PySPH (loop only) | {p['particles']} | {p['steps']} | {p['loop_wall_seconds']:.2f} | {p['particle_steps_per_second']:.3e} |")
print(f"| accrete (setup, run, analysis) | {a.get('particles', '?')} | {a.get('steps', '?')} | {a['wall_seconds']:.2f} | {a['particle_steps_per_second']:.3e} |")
print(f"PySPH wall / accrete wall: {p['loop_wall_seconds'] / a['wall_seconds']:.2f}x; "
      f"accrete / PySPH particle-steps/s: {a['particle_steps_per_second'] / p['particle_steps_per_second']:.2f}x")
PY
