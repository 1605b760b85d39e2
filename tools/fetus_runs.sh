# Sourced by tools/skin_resolution.sh and tools/fetus_steps.sh: OUT, DUR and SRC set by the
# caller; BIN (FETALSIM_BIN, default build/fetalsim); `run NAME [--set key=value]...` runs
# scenarios/fetus_tpd.toml for DUR simulated s into OUT/NAME with the contact and sites at 1 kHz
# (its CPU time and peak memory into OUT/NAME.time, its report into OUT/NAME.log), once: a
# finished run is kept, so that a study interrupted is resumed by starting it again.
BIN="${FETALSIM_BIN:-$SRC/build/fetalsim}"
mkdir -p "$OUT"
common=(--duration "$DUR" --quiet --set output.checkpoint_interval=0 --set output.sites.rate=1000
        --set output.contact.rate=1000 --set output.segment_forces.rate=100)
run() {
  local dir="$1"; shift
  [ -f "$OUT/$dir/done" ] && return
  rm -rf "$OUT/$dir"
  /usr/bin/time -f "%U %M" -o "$OUT/$dir.time" "$BIN" run "$SRC/scenarios/fetus_tpd.toml" --out "$OUT/$dir" "${common[@]}" "$@" > "$OUT/$dir.log"
  touch "$OUT/$dir/done"
}
