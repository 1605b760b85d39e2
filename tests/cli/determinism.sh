#!/usr/bin/env bash
# The same scenario and seed give identical results.h5 datasets (h5diff finds nothing);
# another seed gives different ones.
set -eu
FETALSIM="$1"; SCEN="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$FETALSIM" run "$SCEN" --out "$tmp/a" --duration 3 --quiet > /dev/null
"$FETALSIM" run "$SCEN" --out "$tmp/b" --duration 3 --quiet > /dev/null
h5diff "$tmp/a/results.h5" "$tmp/b/results.h5"
echo "same seed: h5diff finds no difference"
# The one-joint model (learning, delay lines with estimated slopes, /model tables) too; it
# draws its oscillators' initial states and weights from the seed, so another seed differs.
SIMPLE="$(dirname "$SCEN")/default.toml"
"$FETALSIM" run "$SIMPLE" --out "$tmp/s1" --duration 1 --quiet > /dev/null
"$FETALSIM" run "$SIMPLE" --out "$tmp/s2" --duration 1 --quiet > /dev/null
"$FETALSIM" run "$SIMPLE" --out "$tmp/s3" --duration 1 --seed 2 --quiet > /dev/null
h5diff "$tmp/s1/results.h5" "$tmp/s2/results.h5"
echo "one-joint model, same seed: h5diff finds no difference"
if h5diff -q "$tmp/s1/results.h5" "$tmp/s3/results.h5" > /dev/null; then
  echo "FAIL: seeds 1 and 2 gave identical results"; exit 1
fi
echo "another seed: results differ"
