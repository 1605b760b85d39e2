#!/usr/bin/env bash
# provenance.toml names the revision the binary was built from (taken at build time, so a
# rebuild after a commit is not labelled with the configure-time revision), and each resume
# adds its own entry with the resuming binary's revision.
set -eu
FETALSIM="$1"; SRC="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$FETALSIM" run "$SRC/scenarios/pendulum.toml" --out "$tmp/r" --duration 0.2 --quiet > /dev/null
rev=$(sed -n 's/^git_revision = "\(.*\)"$/\1/p' "$tmp/r/provenance.toml" | head -1)
version_rev=$("$FETALSIM" --version | sed -n 's/.*(\(.*\)).*/\1/p')
[ "$rev" = "$version_rev" ] || { echo "FAIL: provenance says '$rev', --version says '$version_rev'"; exit 1; }
if head=$(git -C "$SRC" rev-parse HEAD 2>/dev/null); then
  case "$rev" in
    "$head"|"$head-dirty") ;;
    *) echo "FAIL: provenance revision '$rev' is not HEAD ($head): stale build-time revision?"; exit 1 ;;
  esac
fi
"$FETALSIM" resume "$tmp/r" --duration 0.4 --quiet > /dev/null
n=$(grep -c '^git_revision = ' "$tmp/r/provenance.toml")
[ "$n" -eq 2 ] || { echo "FAIL: expected the run's and the resume's revision, found $n"; exit 1; }
echo "provenance: revision $rev, recorded by run and resume"
