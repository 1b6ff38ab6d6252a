#!/usr/bin/env bash
# The installed package as an outside project meets it: install build/ into a temporary
# prefix, configure examples/custom_env against it in a fresh build folder, build it, run
# its tests, check-env and a 5-second training run through the plugin. Exit non-zero on
# any failure. Usage: scripts/test_example.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
cmake --install "$build" --prefix "$prefix" >/dev/null
for f in bin/asyncrl include/asyncrl/env/plugin.h include/asyncrl/version.h share/asyncrl/plot_run.py \
         share/asyncrl/configs/cartpole_a3c.yaml share/doc/asyncrl/LICENSE lib/cmake/asyncrl/asyncrlConfig.cmake; do
  [[ -e $prefix/$f ]] || { echo "test_example.sh: $f is not installed" >&2; exit 1; }
done
cmake -S examples/custom_env -B "$tmp/example" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$tmp/example" -j "$(nproc 2>/dev/null || echo 2)"
ctest --test-dir "$tmp/example" --output-on-failure
asyncrl=$prefix/bin/asyncrl
plugin=$tmp/example/libpendulum.so
"$asyncrl" envs --plugin "$plugin" | grep -q '^Pendulum-v1 '
"$asyncrl" check-env Pendulum-v1 --plugin "$plugin"
"$asyncrl" train examples/custom_env/pendulum_a3c.yaml --plugin "$plugin" --max-seconds 5 --threads 2 \
  --run-dir "$tmp/run" --plain
grep -q 'id: Pendulum-v1' "$tmp/run/config.yaml"
# the installed asyncrl found its plotting script under share/asyncrl (when matplotlib is there)
if python3 -c 'import matplotlib' 2>/dev/null; then
  [[ -s $tmp/run/curves.png ]] || { echo "test_example.sh: the installed asyncrl drew no curves.png" >&2; exit 1; }
fi
"$tmp/example/train_pendulum" examples/custom_env/pendulum_a3c.yaml "$tmp/run-program" \
  --set runtime.max_seconds=3 --set runtime.threads=2
echo "test_example.sh: the installed package builds and runs examples/custom_env"
