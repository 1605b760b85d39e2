#!/usr/bin/env bash
# The physics skin's convergence study (docs/fetal_body.md, "The physics skin"): the TPD fetus's
# 1.5 s kick-and-reach script (scenarios/fetus_tpd.toml) with its default physics skin ("ref":
# faces about 1.5 mm across, the fluid's 4 mm; models/fetus/body.toml), with the physics before
# the physics skins ("facets": every force over the skin's own 54,432 faces at the flat faces'
# centroids), with physics skins of faces about 1, 2, 3 and 4 mm across on every segment (h1-h4,
# the fluid's 4 mm) and with the fluid's drag over the 1.5 mm physics skin itself (fluid1.5):
# models/fetus/skin_resolution/*.toml (tools/skin_resolution_models.py writes them), plus the
# solver's own scatter at the default (rtol 1e-6 against 1e-8). The tactile points are the
# same in every run (the skin's own mesh carries them).
# 1. Along each run's own trajectory, against the default's: the end sites' largest distance
#    over the run (the hands' and feet's end points), the wall and self-contact forces and
#    contact areas (RMS difference over the run, relative to the reference's RMS), the
#    segments' forces (the same, over all segments), hand-face contact time, the steps and the
#    CPU time.
# 2. At the same states (the default run's, every ms; bench/skin_forces): the same forces and
#    areas of each physics skin against the finest's (h1), so that the forces' own
#    discretisation error is seen apart from the trajectories' parting.
# usage: tools/skin_resolution.sh OUT [DURATION]   (FETALSIM_BIN: the binary, default build/fetalsim)
set -euo pipefail
OUT="$1"; DUR="${2:-1.5}"
SRC="$(cd "$(dirname "$0")/.." && pwd)"
. "$SRC/tools/fetus_runs.sh"
FORCES="${FETALSIM_SKIN_FORCES:-$(dirname "$BIN")/bench/skin_forces}"
run ref --set output.q.rate=1000 --set output.u.rate=1000
run ref_rtol1e-8 --set solver.rtol=1e-8 --set solver.atol=1e-10 --set solver.block_atol=
RES="facets h1 h2 h3 h4 fluid1.5"
for r in $RES; do run "$r" --set model.file="$SRC/models/fetus/skin_resolution/$r.toml"; done
/usr/bin/python3 "$SRC/tools/skin_resolution.py" runs "$OUT" ref ref_rtol1e-8 $RES
# 2. The reference run's states through each physics skin.
/usr/bin/python3 "$SRC/tools/skin_resolution.py" states "$OUT" ref > "$OUT/states.txt"
"$FORCES" "$SRC/scenarios/fetus_tpd.toml" "$OUT/states.txt" > "$OUT/forces_ref.txt"
for r in $RES; do
  "$FORCES" "$SRC/scenarios/fetus_tpd.toml" "$OUT/states.txt" --set model.file="$SRC/models/fetus/skin_resolution/$r.toml" > "$OUT/forces_$r.txt"
done
/usr/bin/python3 "$SRC/tools/skin_resolution.py" forces "$OUT" h1 ref facets h2 h3 h4 fluid1.5
