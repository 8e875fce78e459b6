#!/usr/bin/env bash
# Installs what is missing, builds lscal and runs the main job: the paper's simulation
# experiments (Figs 7-9) for the closed-form, paper and maximum-likelihood estimators.
set -euo pipefail
cd "$(dirname "$0")"
.ci/deps.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j "$(nproc)" --target lscal
out="${1:-out/simulation}"
build/release/calib/cli/lscal simulate --out "$out"
echo "results: $out (CSV and SVG per experiment)"
