#!/usr/bin/env bash
# Seed corpus of the checkpoint fuzz targets: small real files written by agglo.
#   tests/fuzz/checkpoint_corpus.sh AGGLO CORPUS_DIR
# makes CORPUS_DIR/flow/ (an 8^3 and a 16^3 flow checkpoint and field file) and CORPUS_DIR/dnsdem/
# (8^3 DNS-DEM checkpoints with a few dozen particles, before and after collisions).
set -euo pipefail
agglo=$1
corpus=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export ASAN_OPTIONS=detect_leaks=0
mkdir -p "$corpus/flow" "$corpus/dnsdem"
for n in 8 16; do
  "$agglo" flow --grid "$n" --t-end 0.02 --dt 0.01 --fftw-planner estimate --out "$work/flow$n" > /dev/null 2>&1
  cp "$work/flow$n/checkpoint/flow.h5" "$corpus/flow/checkpoint_$n.h5"
  cp "$work/flow$n/field.h5" "$corpus/flow/field_$n.h5"
done
"$agglo" dnsdem --out "$work/dnsdem" --grid 8 --viscosity 0.01 --spin-up 0.2 --particles 40 --radius 0.06 \
  --young 1e8 --max-impact-speed 0.5 --t-end 0.03 --checkpoint-interval 0.01 --keep-checkpoints 4 \
  --output-interval 0.01 --pdf-window 0:1 --size-window 0:1 --quiet > /dev/null 2>&1
cp "$work"/dnsdem/checkpoint/checkpoint_*.h5 "$corpus/dnsdem/"
ls -l "$corpus/flow" "$corpus/dnsdem"
