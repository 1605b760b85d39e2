#!/usr/bin/env bash
# `fetalsim analyze` writes its tables and figures for a short one-joint run; `fetalsim compare`
# of a run with itself is 0 bits and of two layouts is above 0; tools/results_simple.py (the
# M10 batch summary) writes its tables and figures for the two runs, and its circular
# statistics give known values on known angles.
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
# The batch summary, on the two runs as a batch of one seed.
mkdir -p "$tmp/batch" "$tmp/figs"
for layout in uniform uneven; do ln -s "$tmp/$layout" "$tmp/batch/$layout-seed1"; done
/usr/bin/python3 "$SRC/tools/results_simple.py" "$tmp/batch" "$tmp/figs" --from 1 --to 2 > "$tmp/summary.md"
for f in simple_directions.png simple_wno.png simple_learning.png; do
  [ -s "$tmp/figs/$f" ] || { echo "FAIL: results_simple.py did not write $f"; exit 1; }
done
grep -q '^| uniform vs uneven | 1 |' "$tmp/summary.md" || { echo "FAIL: results_simple.py summary lacks the layout pair"; exit 1; }
/usr/bin/python3 - "$SRC/tools/results_simple.py" <<'PY' || { echo "FAIL: circular statistics"; exit 1; }
import importlib.util, math, sys
import numpy as np
spec = importlib.util.spec_from_file_location("rs", sys.argv[1])
rs = importlib.util.module_from_spec(spec)
spec.loader.exec_module(rs)
# Angles symmetric about 350°: circular mean 350°; all equal: spread 0; axis distances.
m, sd = rs.circular(np.radians([340.0, 350.0, 0.0]))
assert abs(m - 350.0) < 1e-9, m
assert rs.circular(np.radians([20.0] * 4))[1] < 1e-6
assert rs.axis_distance(3) == 3 and rs.axis_distance(196) == 16 and rs.axis_distance(290) == 70
# Von Mises-free check of the spread: two angles ±a give R = cos a, sd = sqrt(-2 ln cos a).
a = math.radians(30.0)
assert abs(rs.circular(np.array([a, -a]))[1] - math.degrees(math.sqrt(-2 * math.log(math.cos(a))))) < 1e-9
PY
echo "analyze: 6 files; compare: self $same bits, uniform vs uneven $diff bits"

# Arguments and runs the analyses do not take (issue 22, item 4): exit 2 with a message, never a
# traceback; a window past the run's end is clipped and said.
"$FETALSIM" run "$SRC/scenarios/chain.toml" --out "$tmp/chain" --duration 0.5 --quiet > /dev/null
refuse() {  # refuse WHAT ARGS...: exit 2, a message on stderr, no Python traceback
  local what="$1"; shift
  set +e
  "$FETALSIM" "$@" > "$tmp/out.txt" 2> "$tmp/err.txt"
  local rc=$?
  set -e
  [ "$rc" -eq 2 ] || { echo "FAIL: $what: exit $rc, not 2"; cat "$tmp/err.txt"; exit 1; }
  [ -s "$tmp/err.txt" ] && ! grep -q Traceback "$tmp/err.txt" || { echo "FAIL: $what: no message or a traceback"; cat "$tmp/err.txt"; exit 1; }
  echo "  $what: exit 2: $(head -n1 "$tmp/err.txt")"
}
refuse "--bins -3" analyze "$tmp/uniform" --bins -3
refuse "--bins 0" compare "$tmp/uniform" "$tmp/uneven" --bins 0
refuse "--from 1.5 --to 1.0" analyze "$tmp/uniform" --from 1.5 --to 1.0
refuse "--from 5 --to 10 on a 2 s run" compare "$tmp/uniform" "$tmp/uneven" --from 5 --to 10
refuse "analyze of a passive chain" analyze "$tmp/chain"
refuse "compare of a one-joint run and a chain" compare "$tmp/uniform" "$tmp/chain"
refuse "--times on a one-joint run" analyze "$tmp/uniform" --times 1
"$FETALSIM" analyze "$tmp/uniform" --from 1 --to 10 > "$tmp/clip.txt"
grep -q "direction window 1-2 s (--to 10 s clipped to the run's end, 2 s)" "$tmp/clip.txt" ||
  { echo "FAIL: the clipped window is not said"; cat "$tmp/clip.txt"; exit 1; }
tr -d "\r" < "$tmp/uniform/analysis/summary.csv" | grep -qx "window_to_s,2.0" || { echo "FAIL: summary's window end"; exit 1; }
echo "analyze and compare refuse bad arguments and runs with exit 2, and say what they clip"
