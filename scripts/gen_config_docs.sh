#!/usr/bin/env bash
# Regenerates docs/CONFIG.md from the config field tables (src/io/config.cc): builds
# test_io and runs the docs test with ASYNCRL_REGENERATE=1. Usage: gen_config_docs.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
if [[ ! -f "$build/build.ninja" && ! -f "$build/Makefile" ]]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
cmake --build "$build" --target test_io
ASYNCRL_REGENERATE=1 "$build/test_io" --gtest_filter='ConfigDocs.ConfigMdIsUpToDate'
echo "gen_config_docs.sh: wrote docs/CONFIG.md"
