#!/usr/bin/env bash
# The installed package works for an outside program: `cmake --install` into a temporary
# prefix, configure examples/ on its own with find_package(ExotEngine), build it, and run the
# robot example on data/demo_clip with the tiny model.
# Usage: test_install.sh SOURCE_DIR BUILD_DIR TINY_MODEL
set -euo pipefail
src=$1; build=$2; model=$3
work=$(mktemp -d "${TMPDIR:-/tmp}/exot_install.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix

cmake --install "$build" --prefix "$prefix" >"$work/install.log"
for f in include/exot/exot.h bin/exot; do
  [ -f "$prefix/$f" ] || { echo "not installed: $f"; exit 1; }
done
config=$(find "$prefix" -name ExotEngineConfig.cmake)
[ -n "$config" ] || { echo "no ExotEngineConfig.cmake under $prefix"; exit 1; }
lib=$(find "$prefix" -name libexot_tracker_api.a)
[ -n "$lib" ] || { echo "no libexot_tracker_api.a under $prefix"; exit 1; }
# The package must not point back into the source or build tree.
if grep -rqs -e "$build" -e "$src/" "$(dirname "$config")"; then
  echo "installed CMake files refer to the build or source tree:"; grep -rn -e "$build" -e "$src/" "$(dirname "$config")"
  exit 1
fi
# The public header pulls in no internal or OpenCV header.
if grep -n '#include' "$prefix/include/exot/exot.h" | grep -v -E '<(cstddef|cstdint|limits|memory|string|vector)>'; then
  echo "exot.h includes more than the standard library"; exit 1
fi

# Configure and build the example out of tree, against the installed package only.
cmake -S "$src/examples" -B "$work/example" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >"$work/configure.log" \
  || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/example" -j2 >"$work/build.log" || { cat "$work/build.log"; exit 1; }

out=$("$work/example/robot_example" "$model" "$src/data/demo_clip")
echo "$out" | tail -3
echo "$out" | grep -q "^done: 39 frames tracked" || { echo "unexpected example output"; echo "$out"; exit 1; }
# The installed command-line tool runs too.
"$prefix/bin/exot" track --weights "$model" --frames "$src/data/demo_clip" --max-frames 3 --jsonl --threads 1 \
  2>/dev/null | grep -vc '"event"' | grep -qx 3 || { echo "installed exot track failed"; exit 1; }
echo "install test: ok ($prefix)"
