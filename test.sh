#!/usr/bin/env bash
# Installs what is missing, builds lscal with warnings as errors, and runs the whole test suite,
# then builds and runs it again under AddressSanitizer + UndefinedBehaviorSanitizer, then fuzzes the readers.
set -euo pipefail
cd "$(dirname "$0")"
source .ci/stages.sh  # prints each stage's wall time and the total at the end
stage "packages" .ci/deps.sh
jobs=$(nproc)
# The VM test's downloaded kernel and its gpio-sim module, shared by both ctest stages.
export LSCAL_VM_CACHE=${LSCAL_VM_CACHE:-$PWD/build/vm-cache}
common=(-G Ninja -DLSCAL_WERROR=ON -DLSCAL_WITH_ARAVIS=ON -DLSCAL_WITH_V4L2=ON -DLSCAL_WITH_GPIOD=ON -DLSCAL_WITH_WEB=ON)
# ccache (in .ci/packages.txt): the core-only build below compiles the same calibration core with
# the same flags as the release build, so on a fresh machine it is served from the cache, and a
# second run of this script rebuilds only what changed. Paths are relative to the checkout
# (CCACHE_BASEDIR), so every build directory shares the cache.
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD} CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-true}
  export CCACHE_DIR=${CCACHE_DIR:-$PWD/build/ccache}
fi
common+=("${launcher[@]}")

release_build() {
  cmake -S . -B build/release "${common[@]}" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build/release -j "$jobs"
}
stage "release build" release_build
stage "release ctest" ctest --test-dir build/release --output-on-failure -j "$jobs"

# -O1 without debug info keeps the (template-heavy) sanitized build affordable on 2 cores;
# assertions stay enabled (no NDEBUG). A unity build (8 sources per unit) parses the Eigen, Ceres,
# OpenCV and gtest headers once per unit rather than once per file: the five daemon integration test
# files take 44 s of CPU as one unit against 101 s apart. The release build above stays one unit per
# file, so every file still compiles on its own.
asan_build() {
  cmake -S . -B build/asan "${common[@]}" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 \
    -DLSCAL_SANITIZE=address,undefined -DLSCAL_BUILD_BENCH=OFF -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=8 >/dev/null
  cmake --build build/asan -j "$jobs"
}
stage "ASan+UBSan build" asan_build
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  stage "ASan+UBSan ctest" ctest --test-dir build/asan --output-on-failure -j "$jobs"

# Each reader's libFuzzer target for 30 s (tests/fuzz, clang + ASan + UBSan); builds its own tree.
stage "fuzzing (build + 30 s per target)" tests/fuzz/run_fuzzers.sh 30

# The calibration core alone, every hardware option OFF.
core_build_and_tests() {
  cmake -S . -B build/core -G Ninja "${launcher[@]}" -DLSCAL_WERROR=ON -DCMAKE_BUILD_TYPE=Release -DLSCAL_BUILD_BENCH=OFF \
    -DLSCAL_WITH_ARAVIS=OFF -DLSCAL_WITH_V4L2=OFF -DLSCAL_WITH_GPIOD=OFF -DLSCAL_WITH_SYSTEMD=OFF >/dev/null
  cmake --build build/core -j "$jobs" --target lscal_calib_tests
  ctest --test-dir build/core --output-on-failure -j "$jobs" -L '^(core|model|measure|estimate|session|simulate)$'
}
stage "core-only build + tests" core_build_and_tests
