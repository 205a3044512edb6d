#!/usr/bin/env bash
# Installs every build, run and test dependency of shimmy from Debian 12 packages.
# Idempotent: packages already present are left as they are.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git
  # numerics (OpenBLAS's pthread build, linked from its static archive: its serial one is
  # not safe to call from several threads at once, io/blas.h; the stages set it to one thread)
  libeigen3-dev libspectra-dev libsuitesparse-dev libblas-dev liblapack-dev libopenblas0-pthread
  libopenblas-pthread-dev libsundials-dev
  # geometry and meshing
  libassimp-dev libgmsh-dev
  # I/O, configuration, CLI, logging
  libhdf5-dev libtomlplusplus-dev libcli11-dev libspdlog-dev libfmt-dev nettle-dev
  # inspecting the outputs from the shell (h5dump, h5ls)
  hdf5-tools
  # tests: framework, reference solver, reference tables, h5py/scipy reader check
  libgtest-dev libgmock-dev calculix-ccx calculix-ccx-test python3 python3-h5py python3-scipy python3-numpy python3-vtk9
  # pictures (bifurcation diagrams, eigenvalue traces)
  python3-matplotlib
  # fuzzing the readers (fuzz/run.sh: clang's libFuzzer); the sources' format (.clang-format)
  clang libclang-rt-14-dev clang-format
  # benchmarks: AUTO-07p (the field's reference continuation code) and its Fortran compiler
  libbenchmark-dev auto-07p gfortran
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
