#!/usr/bin/env bash
# Installs what haze needs, then builds and runs every test:
#   1. gcc, Release, warnings as errors: the whole CTest suite
#   2. clang-format: the sources are formatted with the repo's .clang-format
#   3. clang, Debug at -O1, AddressSanitizer + UndefinedBehaviorSanitizer, warnings as errors:
#      the whole suite again
# Exits non-zero on any failure. HAZE_TEST_SANITIZE=0 skips step 3 (it doubles the build time).
set -euo pipefail
cd "$(dirname "$0")"
./deps.sh clang clang-format
jobs="$(nproc)"

echo "== gcc Release -DHAZE_WERROR=ON"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DHAZE_WERROR=ON -DCMAKE_C_COMPILER=gcc \
      -DCMAKE_CXX_COMPILER=g++ >/dev/null
cmake --build build -j"$jobs"
(cd build && ctest --output-on-failure -j"$jobs")

echo "== clang-format --dry-run --Werror"
git ls-files '*.c' '*.h' '*.cpp' | xargs clang-format --dry-run --Werror
echo "clang-format: clean"

if [ "${HAZE_TEST_SANITIZE:-1}" != "0" ]; then
  echo "== clang Debug -DHAZE_SANITIZE=address,undefined -DHAZE_WERROR=ON"
  # -O1: the sanitizers' own advice for usable speed (OpenVDB's templates at -O0 dominate the
  # suite's time); asserts stay on, as in any Debug build.
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DHAZE_SANITIZE=address,undefined \
        -DHAZE_WERROR=ON -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
        -DCMAKE_C_FLAGS_DEBUG="-O1 -g" -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" >/dev/null
  cmake --build build-asan -j"$jobs"
  (cd build-asan && ASAN_OPTIONS=detect_leaks=1 ctest --output-on-failure -j"$jobs")
fi
