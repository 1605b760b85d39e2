#!/usr/bin/env bash
# Runs one scenario with two fetalsim binaries over the same seeds and prints the direction
# distributions' Jensen-Shannon divergence between the builds per seed, beside the divergence
# between seeds within each build (the seed-to-seed spread): whether a change of the engine
# moves the one-joint results by more than the seeds do.
# usage: tools/compare_builds.sh OLD_BIN NEW_BIN OUT_DIR [SCENARIO] [DURATION] [SEEDS] [FROM]
set -euo pipefail
old=$1 new=$2 out=$3
scenario=${4:-scenarios/simple_uneven.toml}
duration=${5:-300}
seeds=${6:-1,2,3}
from=${7:-30}
mkdir -p "$out"
IFS=, read -ra S <<< "$seeds"
for s in "${S[@]}"; do
  for b in old new; do
    bin=$old; [ "$b" = new ] && bin=$new
    d="$out/$b-seed$s"
    [ -f "$d/status.toml" ] && grep -q 'status = "complete"' "$d/status.toml" && continue
    rm -rf "$d"
    "$bin" run "$scenario" --seed "$s" --duration "$duration" --out "$d" --quiet > "$d.log" 2>&1
  done
done
js() { "$new" compare "$1" "$2" --from "$from" --to "$duration" | sed -n 's/^jensen_shannon_bits = //p'; }
echo "seed,js_old_vs_new"
for s in "${S[@]}"; do echo "$s,$(js "$out/old-seed$s" "$out/new-seed$s")"; done
echo "build,seed_a,seed_b,js_between_seeds"
for b in old new; do
  for ((i = 0; i < ${#S[@]}; ++i)); do
    for ((j = i + 1; j < ${#S[@]}; ++j)); do
      echo "$b,${S[i]},${S[j]},$(js "$out/$b-seed${S[i]}" "$out/$b-seed${S[j]}")"
    done
  done
done
