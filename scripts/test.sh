#!/usr/bin/env bash
# Installs what is missing, builds build/ and runs the whole test suite, builds the worked
# example against an installed prefix (scripts/test_example.sh), then the
# concurrency tests again in a ThreadSanitizer build (build-tsan/) and the checkpoint
# reader and its fuzz test in an AddressSanitizer build (build-asan/).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
# the ALE adapter and its Tetris tests (docs/ENVS.md, Atari): the ALE built from its source
# tarball into build/ale-prefix once (about 3-6 minutes on 2 cores; later runs reuse it), when
# the tarball is there: $ASYNCRL_ALE_TARBALL, else ../shared/third_party/ale-*.tar.gz
ale_args=()
ale_tarball=${ASYNCRL_ALE_TARBALL:-$(ls -1 ../shared/third_party/ale-*.tar.gz 2>/dev/null | tail -n 1 || true)}
if [[ -n "$ale_tarball" && -f "$ale_tarball" ]]; then
  ASYNCRL_ALE_TARBALL=$ale_tarball ./scripts/build_ale.sh build
  ale_args=(-DCMAKE_PREFIX_PATH="$PWD/build/ale-prefix")
else
  echo "test.sh: ALE tests skipped: no ALE source tarball (set ASYNCRL_ALE_TARBALL or put ale-*.tar.gz in ../shared/third_party)"
fi
./scripts/build.sh "${ale_args[@]}"
(cd build && ctest --output-on-failure -j "$(nproc 2>/dev/null || echo 2)")

# the installed package: examples/custom_env built against a temporary prefix, its plugin
# through check-env and a 5-second training run
./scripts/test_example.sh build

# ThreadSanitizer: the concurrency tests (suites named *Concurrency*: lock-free server, workers, trainer,
# the Python vector env's step pool)
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DASYNCRL_SANITIZE=thread \
  -DASYNCRL_BUILD_BENCH=OFF >/dev/null
cmake --build build-tsan -j "$jobs" --target test_optim test_runtime test_python
(cd build-tsan && TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
  ctest --output-on-failure -R Concurrency)

# AddressSanitizer: the checkpoint reader against randomly mutated files (10,000 mutations),
# and the decompressors against damaged streams and lying lengths
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DASYNCRL_SANITIZE=address \
  -DASYNCRL_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan -j "$jobs" --target test_io test_util
(cd build-asan && ASYNCRL_FUZZ_ITERATIONS=${ASYNCRL_FUZZ_ITERATIONS:-10000} ASAN_OPTIONS=detect_leaks=1 \
  ctest --output-on-failure -R 'Checkpoint|Compress')
echo "test.sh: all tests passed"
