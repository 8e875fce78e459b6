#!/usr/bin/env bash
# ThreadSanitizer run of lscal's threaded code and its tests: acquire (the cameras' delivery
# threads, the Aravis receive thread, the capture recorder) and lscald (event loop, worker and
# button threads; the integration tests start the instrumented lscald, which exits 66 on a report,
# so its test fails). Suppressions, each with its reason: tests/tsan.supp.
# Not a test.sh stage (it would add ~15 min to CI on 2 cores); run it locally:
#   tests/run_tsan.sh [BUILD_DIR]        (default build/tsan)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/tsan}
cmake -S . -B "$build" -G Ninja -DLSCAL_WERROR=ON -DLSCAL_WITH_ARAVIS=ON -DLSCAL_WITH_V4L2=ON \
  -DLSCAL_WITH_GPIOD=ON -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 \
  -DLSCAL_SANITIZE=thread -DLSCAL_BUILD_BENCH=OFF >/dev/null
targets=(lscal_acquire_tests lscal_aravis_tests lscal_daemon_tests lscal_daemon_integration_tests
         lscal_daemon_gige_tests)
cmake --build "$build" -j "$(nproc)" --target "${targets[@]}" lscald lscalctl
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$PWD/tests/tsan.supp"
export LSCAL_KILL_ITERATIONS=${LSCAL_KILL_ITERATIONS:-20}
for t in "${targets[@]}"; do
  echo "== $t" >&2
  (cd "$build/tests" && "./$t" --gtest_brief=1)
done
