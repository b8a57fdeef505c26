#!/usr/bin/env bash
# Installs what finesse needs to build and test on Debian 12, with apt-get
# only. Idempotent: when every package is present it changes nothing and
# needs no network. Run as root (or with sudo available).
set -euo pipefail

packages=(
  g++ cmake make              # toolchain
  libeigen3-dev               # Eigen 3.4: small dense vectors and matrices
  libtbb-dev                  # oneTBB 2021: the per-step flow graph
  libsuitesparse-dev          # CHOLMOD: sparse Cholesky
  libopenblas0-pthread        # BLAS for CHOLMOD, safe from two threads at once (finesse gives it one thread per call)
  nlohmann-json3-dev          # scene files, --json output
  libcli11-dev                # the finesse command line
  libgmp-dev                  # exact rationals (CCD benchmark queries)
  doctest-dev                 # tests
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

sudo=""
if [ "$(id -u)" != 0 ]; then sudo="sudo"; fi
echo "setup-debian: installing ${missing[*]}" >&2
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
