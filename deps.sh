#!/usr/bin/env bash
# Installs the Debian packages haze builds with, if any is missing. Used by quickstart.sh and
# test.sh; safe to run again. Extra package names on the command line are installed too.
set -euo pipefail
packages=(cmake make g++ pkg-config
          libopenvdb-dev libboost-dev libboost-iostreams-dev  # OpenVDB 10 and what its headers need
          libopenexr-dev                                      # OpenEXR 3.1 C core (openexr.h)
          libtbb-dev                                          # oneTBB: the parallel-for
          libcjson-dev                                        # scene files and --json output
          libpng-dev                                          # --png previews
          libcmocka-dev                                       # unit tests under CTest
          python3 binutils                                    # tests/layering.py reads the objects with nm
          libclang-rt-14-dev                                  # clang's sanitizer and libFuzzer runtimes
          help2man man-db                                     # the man page haze.1, and man -l in its test
          openimageio-tools                                   # oiiotool: an independent EXR reader in tests
          slurmctld slurmd slurm-client munge                 # the farm test's single-node Slurm cluster
          python3-openimageio python3-numpy openexr           # OpenImageIO's Python reader (default look, AOV/deep tests), exrheader
          libopenvdb-tools                                    # vdb_render: --gain's test brightens as its -gain does
          "$@")
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "deps.sh: installing ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
