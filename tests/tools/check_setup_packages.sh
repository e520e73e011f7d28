#!/usr/bin/env bash
# tools/setup_debian.sh's package lists are complete and true, and the README names them:
#   - each file the build, the tests and the tools really use (headers and libraries the build
#     found, the static archives, the Python modules, the programs) belongs to a listed package
#     or to one it depends on (two levels), and the engine's own to the --runtime list;
#   - the --runtime list holds nothing only the tests or tools need (torch, LLVM, skimage ...);
#   - the README's "two commands" section lists exactly the two lists.
# Usage: check_setup_packages.sh SOURCE_DIR PYTHON
set -euo pipefail
src=$1; python=$2
setup=$src/tools/setup_debian.sh
mapfile -t runtime < <(bash "$setup" --list --runtime)
mapfile -t all < <(bash "$setup" --list)
fail=0
err() { echo "FAIL: $*"; fail=1; }

# A package and what it depends on, two levels down (alternatives: every choice).
closure() {
  local level1 level2
  level1=$(apt-cache depends --no-recommends --no-suggests --no-conflicts --no-breaks --no-replaces --no-enhances "$@" 2>/dev/null |
           sed -n 's/^ *|\{0,1\}\(Pre\)\{0,1\}Depends: //p' | sed 's/[<>]//g' | sort -u)
  level2=$(apt-cache depends --no-recommends --no-suggests --no-conflicts --no-breaks --no-replaces --no-enhances $level1 2>/dev/null |
           sed -n 's/^ *|\{0,1\}\(Pre\)\{0,1\}Depends: //p' | sed 's/[<>]//g' | sort -u)
  printf '%s\n' "$@" $level1 $level2 | sed 's/:amd64$//' | sort -u
}
runtime_closure=$(closure "${runtime[@]}")
all_closure=$(closure "${all[@]}")

# owner FILE: the packages that own FILE (after symlinks), one a line.
owner() { dpkg -S "$(readlink -f "$1")" 2>/dev/null | sed 's/: .*//; s/, /\n/g; s/:amd64//g' | sort -u; }
# uses LIST_NAME WHAT FILE: FILE exists and one of its owners is in the list's closure.
uses() {
  local list=$1 what=$2 file=$3 closure_set owners
  [ "$list" = runtime ] && closure_set=$runtime_closure || closure_set=$all_closure
  [ -e "$file" ] || { err "$what: $file is missing (is its package installed?)"; return; }
  owners=$(owner "$file")
  [ -n "$owners" ] || { err "$what: no package owns $file"; return; }
  if ! comm -12 <(echo "$owners") <(echo "$closure_set") | grep -q .; then
    err "$what: $file belongs to $(echo $owners), which the $list list does not bring in"
  fi
}
gcc_file() { g++ -print-file-name="$1"; }
pymod() { "$python" -c "import $1, os; print(os.path.realpath($1.__file__))" 2>/dev/null || echo "/missing/python/$1"; }

uses runtime "compiler" "$(command -v g++)"
uses runtime "cmake" "$(command -v cmake)"
uses runtime "pkg-config (exot.pc)" "$(command -v pkg-config)"
uses runtime "stb_image" /usr/include/stb/stb_image.h
uses runtime "OpenBLAS header" /usr/include/x86_64-linux-gnu/cblas.h
uses runtime "OpenBLAS (dynamic)" /usr/lib/x86_64-linux-gnu/libopenblas.so
uses runtime "OpenBLAS (static)" /usr/lib/x86_64-linux-gnu/libopenblas.a
uses runtime "libgfortran.a (static build)" "$(gcc_file libgfortran.a)"
uses runtime "libquadmath.a (static build)" "$(gcc_file libquadmath.a)"
uses runtime "OpenCV videoio" /usr/include/opencv4/opencv2/videoio.hpp
uses runtime "OpenCV videoio library" /usr/lib/x86_64-linux-gnu/libopencv_videoio.so
uses all "doctest" /usr/include/doctest/doctest.h
uses all "OpenCV imgproc (resize reference)" /usr/include/opencv4/opencv2/imgproc.hpp
uses all "OpenCV core" /usr/lib/x86_64-linux-gnu/libopencv_core.so
uses all "file (static check)" "$(command -v file)"
uses all "clang (fuzzers, sanitizers)" "$(command -v clang++ || echo /missing/clang++)"
uses all "libFuzzer runtime" "$(clang++ -print-file-name=libclang_rt.fuzzer-x86_64.a 2>/dev/null || echo /missing/libfuzzer)"
uses all "llvm-symbolizer" "$(command -v llvm-symbolizer || echo /missing/llvm-symbolizer)"
uses all "the system Python" "$python"
for m in torch numpy cv2 PIL skimage; do uses all "Python module $m" "$(pymod $m)"; done
uses all "photographs for the demo scenes" /usr/share/backgrounds/mate/nature

# The runtime list is the engine's alone.
for p in python3-torch python3-numpy llvm clang libclang-rt-14-dev python3-skimage mate-backgrounds doctest-dev file; do
  printf '%s\n' "${runtime[@]}" | grep -qx "$p" && err "--runtime installs $p, which only tests or tools need"
done
[ ${#runtime[@]} -lt ${#all[@]} ] || err "--runtime is not smaller than the full list"

# The README names exactly these lists, in its "two commands" section.
section=$(sed -n '/^## The two commands/,/^## /p' "$src/README.md")
spans=$(echo "$section" | tr '\n' ' ' | grep -o '`[^`]*`' | tr -d '`' | awk 'NF >= 5')
readme_runtime=$(echo "$spans" | sed -n 1p | tr ' ' '\n' | sort)
readme_rest=$(echo "$spans" | sed -n 2p | tr ' ' '\n' | sort)
want_rest=$(comm -23 <(printf '%s\n' "${all[@]}" | sort) <(printf '%s\n' "${runtime[@]}" | sort))
[ "$readme_runtime" = "$(printf '%s\n' "${runtime[@]}" | sort)" ] || err "README's runtime list differs: $(echo $readme_runtime) vs ${runtime[*]}"
[ "$readme_rest" = "$want_rest" ] || err "README's test/tool list differs: $(echo $readme_rest) vs $(echo $want_rest)"

[ "$fail" = 0 ] && echo "setup packages: ok (${#runtime[@]} runtime, ${#all[@]} in all)"
exit $fail
