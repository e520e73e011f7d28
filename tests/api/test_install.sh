#!/usr/bin/env bash
# The installed package works for an outside program: `cmake --install` into a prefix under the
# build directory, configure examples/ on its own with find_package(ExotEngine), build it, and
# run the robot example on data/demo_clip with the tiny model; then the same example compiled
# with plain g++ and `pkg-config --cflags --libs exot` (lib/pkgconfig/exot.pc).
# Usage: test_install.sh SOURCE_DIR BUILD_DIR TINY_MODEL
set -euo pipefail
src=$1; build=$2; model=$3
work=$build/install_test
rm -rf "$work"
mkdir -p "$work"
prefix=$work/prefix

cmake --install "$build" --prefix "$prefix" >"$work/install.log"
for f in include/exot/exot.h bin/exot lib/pkgconfig/exot.pc; do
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

# Without CMake: pkg-config finds the package from the prefix alone (the .pc file names no
# absolute path), and the example built with its flags gives the same output.
if grep -n -e "$build" -e "$src/" "$prefix/lib/pkgconfig/exot.pc"; then echo "exot.pc refers to the build or source tree"; exit 1; fi
flags=$(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags --libs exot)
echo "pkg-config --cflags --libs exot: $flags"
g++ -O2 -o "$work/robot_example_pc" "$src/examples/robot_example.cpp" $flags 2>"$work/pc_build.log" \
  || { cat "$work/pc_build.log"; exit 1; }
out_pc=$("$work/robot_example_pc" "$model" "$src/data/demo_clip")
no_times() { sed -E 's/[0-9.]+ ms/T ms/g'; }  # the same output but for the timings
[ "$(echo "$out_pc" | no_times)" = "$(echo "$out" | no_times)" ] \
  || { echo "the pkg-config build prints something else"; diff <(echo "$out" | no_times) <(echo "$out_pc" | no_times); exit 1; }
[ "$(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --modversion exot)" = "$("$prefix/bin/exot" --version | cut -d' ' -f2)" ] \
  || { echo "exot.pc's version differs from exot --version"; exit 1; }

# The installed command-line tool runs too.
"$prefix/bin/exot" track --weights "$model" --frames "$src/data/demo_clip" --max-frames 3 --jsonl --threads 1 \
  2>/dev/null | grep -vc '"event"' | grep -qx 3 || { echo "installed exot track failed"; exit 1; }
echo "install test: ok ($prefix)"
