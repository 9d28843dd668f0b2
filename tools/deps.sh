#!/bin/sh
# Install the Debian packages shearjam needs, only those missing; quiet when all are present.
# Called by `make deps` (and so by `make demo` / `make test`). Idempotent.
#   tools/deps.sh          the build, the tests and the plots
#   tools/deps.sh figures  also ffmpeg, which encodes Movie 1 (`make figures`)
#   tools/deps.sh fuzz     also clang (libFuzzer and its sanitizer runtimes: `make fuzz`)
#   tools/deps.sh interop  also python3-paraview and xvfb (`make check-interop`; large)
#   tools/deps.sh slurm    also slurm-wlm and munge (`make check-slurm`)
set -eu
PKGS="build-essential pkg-config libsuitesparse-dev libopenblas-dev libhdf5-dev libinih-dev \
libcmocka-dev python3-matplotlib python3-h5py python3-numpy python3-mdanalysis parallel"
[ "${1:-}" = figures ] && PKGS="$PKGS ffmpeg"
[ "${1:-}" = fuzz ] && PKGS="$PKGS clang"
[ "${1:-}" = interop ] && PKGS="$PKGS python3-paraview xvfb"
[ "${1:-}" = slurm ] && PKGS="$PKGS slurm-wlm munge"
missing=""
for p in $PKGS; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done
[ -z "$missing" ] && exit 0
echo "deps: installing$missing" >&2
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
# A stale or empty package list makes install fail on a fresh machine: refresh once.
$SUDO apt-get update -qq >/dev/null
$SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null
