#!/usr/bin/env bash
# Builds the Arcade Learning Environment's C++ library from its source tarball and installs it
# into a prefix that asyncrl's CMake finds (find_package(ale CONFIG) with CMAKE_PREFIX_PATH).
#
#   scripts/build_ale.sh [WORK_DIR]
#
# WORK_DIR (default build/) receives third_party/ale (the unpacked source), third_party/ale-build
# and ale-prefix (the install). The tarball is $ASYNCRL_ALE_TARBALL, else the newest
# ../shared/third_party/ale-*.tar.gz next to the repository. Without a tarball it prints one line
# and exits 0. Idempotent: ale-prefix/.stamp records the tarball's sha256 and a later run with the
# same tarball reuses the install. The ALE is GPL-2.0: it is built and linked here, its source
# never enters this repository.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$repo/build}
mkdir -p "$work"
work=$(cd "$work" && pwd)

tarball=${ASYNCRL_ALE_TARBALL:-}
if [[ -z "$tarball" ]]; then
  tarball=$(ls -1 "$repo"/../shared/third_party/ale-*.tar.gz 2>/dev/null | tail -n 1 || true)
fi
if [[ -z "$tarball" || ! -f "$tarball" ]]; then
  echo "build_ale.sh: skipped: no ALE source tarball (set ASYNCRL_ALE_TARBALL or put ale-*.tar.gz in ../shared/third_party)"
  exit 0
fi

prefix=$work/ale-prefix
stamp=$prefix/.stamp
sum=$(sha256sum "$tarball" | cut -d' ' -f1)
if [[ -f "$stamp" && "$(cat "$stamp")" == "$sum" && -d "$prefix/lib" ]]; then
  echo "build_ale.sh: reusing $prefix (tarball sha256 ${sum:0:12})"
  exit 0
fi

src_root=$work/third_party
rm -rf "$src_root/ale" "$src_root/ale-build" "$prefix"
mkdir -p "$src_root"
tar xzf "$tarball" -C "$src_root"
[[ -f "$src_root/ale/CMakeLists.txt" ]] || { echo "build_ale.sh: $tarball has no ale/CMakeLists.txt" >&2; exit 1; }

launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
jobs=${ASYNCRL_ALE_JOBS:-2}
start=$(date +%s)
cmake -S "$src_root/ale" -B "$src_root/ale-build" "${generator[@]}" "${launcher[@]}" \
  -DBUILD_PYTHON_LIB=OFF -DSDL_SUPPORT=OFF -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_POSITION_INDEPENDENT_CODE=ON >/dev/null
cmake --build "$src_root/ale-build" -j "$jobs" >/dev/null
cmake --install "$src_root/ale-build" --prefix "$prefix" >/dev/null
# The ROM the ALE ships (a free homebrew Tetris) is what asyncrl's ALE tests run on.
mkdir -p "$prefix/roms"
cp "$src_root/ale/tests/resources/tetris.bin" "$prefix/roms/tetris.bin"
echo "$sum" >"$stamp"
echo "build_ale.sh: built and installed the ALE into $prefix in $(($(date +%s) - start)) s"
