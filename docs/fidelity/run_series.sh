#!/usr/bin/env bash
# Run presets of one variant directory (made by make_variants.py) at N particles per body,
# two runs at a time on one thread each, skipping runs that already have a result.
# usage: docs/fidelity/run_series.sh ACCRETE_BINARY VARIANT_DIR N OUT_DIR PRESET...
set -u
bin=$1 dir=$2 n=$3 out=$4
shift 4
mkdir -p "$out"
for p in "$@"; do echo "$p"; done | xargs -P 2 -I{} sh -c \
  "[ -f '$out/{}/result.json' ] || '$bin' run '$dir/{}.toml' --particles $n --out '$out/{}' -q --threads 1 --snapshot-every 0 > '$out/{}.log' 2>&1"
