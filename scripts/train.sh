#!/usr/bin/env bash
# Installs what is missing, builds, and trains the default config with live progress.
# Extra arguments go to `asyncrl train` (for example --threads 4 or --set optim.lr=0.001).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
exec ./build/asyncrl train configs/cartpole_a3c.yaml "$@"
