#!/usr/bin/env bash
# `fetalsim analyze` writes its tables and figures for a short one-joint run; `fetalsim compare`
# of a run with itself is 0 bits and of two layouts is above 0.
set -eu
FETALSIM="$1"; SRC="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for layout in uniform uneven; do
  "$FETALSIM" run "$SRC/scenarios/simple_$layout.toml" --out "$tmp/$layout" --duration 2 --quiet \
    --set output.circuit_params.rate=1.0 > /dev/null
done
"$FETALSIM" analyze "$tmp/uniform" > /dev/null
for f in direction.csv direction.png wno_top_ring.csv wno_top_ring.png timeseries.png summary.csv; do
  [ -s "$tmp/uniform/analysis/$f" ] || { echo "FAIL: analysis/$f missing"; exit 1; }
done
# The W_NO table is 12 oscillators × 12 points plus a header row.
[ "$(wc -l < "$tmp/uniform/analysis/wno_top_ring.csv")" -eq 13 ] || { echo "FAIL: wno_top_ring.csv shape"; exit 1; }
same=$("$FETALSIM" compare "$tmp/uniform" "$tmp/uniform" | sed -n 's/jensen_shannon_bits = //p')
diff=$("$FETALSIM" compare "$tmp/uniform" "$tmp/uneven" | sed -n 's/jensen_shannon_bits = //p')
/usr/bin/python3 -c "import sys; a, b = float('$same'), float('$diff'); sys.exit(0 if a == 0 and 0 < b <= 1 else 1)" \
  || { echo "FAIL: compare gave $same (self) and $diff (layouts)"; exit 1; }
echo "analyze: 6 files; compare: self $same bits, uniform vs uneven $diff bits"
