#!/usr/bin/env bash
# Installs fetalsim's build and run dependencies from Debian 12's archive (no other source).
# --no-install-recommends: libsundials-dev would otherwise pull MPI, PETSc, hypre and Trilinos.
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
PKGS=(
  build-essential cmake git pkg-config
  libeigen3-dev libsimbody-dev libsundials-dev libccd-dev libfcl-dev doctest-dev
  libtomlplusplus-dev libcli11-dev libhdf5-dev hdf5-tools libtinyxml2-dev libmujoco-dev zlib1g-dev
  python3 python3-numpy python3-matplotlib python3-h5py
  clang libclang-rt-14-dev  # tools/fuzz.sh only: clang++ with libFuzzer and the sanitizers
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
