#!/usr/bin/env bash
# The same scenario and seed give identical results.h5 files, compared strictly
# (tests/tools/h5compare.py: names, shapes, dtypes, chunking, attributes, bytes); another seed
# gives different ones.
set -eu
FETALSIM="$1"; SCEN="$2"
H5COMPARE=(/usr/bin/python3 "$(dirname "$0")/../tools/h5compare.py")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$FETALSIM" run "$SCEN" --out "$tmp/a" --duration 3 --quiet > /dev/null
"$FETALSIM" run "$SCEN" --out "$tmp/b" --duration 3 --quiet > /dev/null
"${H5COMPARE[@]}" "$tmp/a/results.h5" "$tmp/b/results.h5"
echo "same seed: equal"
# The one-joint model (learning, delay lines with estimated slopes, /model tables) too; it
# draws its oscillators' initial states and weights from the seed, so another seed differs.
SIMPLE="$(dirname "$SCEN")/default.toml"
"$FETALSIM" run "$SIMPLE" --out "$tmp/s1" --duration 1 --quiet > /dev/null
"$FETALSIM" run "$SIMPLE" --out "$tmp/s2" --duration 1 --quiet > /dev/null
"$FETALSIM" run "$SIMPLE" --out "$tmp/s3" --duration 1 --seed 2 --quiet > /dev/null
"${H5COMPARE[@]}" "$tmp/s1/results.h5" "$tmp/s2/results.h5"
echo "one-joint model, same seed: equal"
set +e
"${H5COMPARE[@]}" --quiet "$tmp/s1/results.h5" "$tmp/s3/results.h5"
rc=$?
set -e
[ "$rc" -eq 1 ] || { echo "FAIL: seeds 1 and 2: the comparer exited $rc, expected 1 (different)"; exit 1; }
echo "another seed: results differ"
