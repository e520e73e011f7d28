#!/usr/bin/env bash
# Installs what the engine needs from Debian's packages only. Run as root (or with sudo). Safe
# to run again: already-installed packages are kept.
#   setup_debian.sh            everything: the engine, the tests, the tools, CI (tools/test.sh)
#   setup_debian.sh --runtime  only building and running the engine: the exot binary (dynamic
#                              and static), the library, the demo (tools/demo.sh)
#   setup_debian.sh --list [--runtime]   print the package names, one a line, install nothing
set -euo pipefail
RUNTIME=(
  build-essential cmake                      # compiler, build
  pkg-config                                 # programs built against the installed exot.pc
  libopenblas-dev                            # the benchmark's baseline GEMM path (exot bench)
  libgfortran-12-dev                         # libgfortran.a, which the static libopenblas.a needs (-DEXOT_STATIC=ON)
  libstb-dev                                 # stb_image: PNG/JPEG decoding
  libopencv-videoio-dev                      # dynamic build: video files, cameras, --visualize OUT.mp4
)
DEVELOPMENT=(
  file                                       # the static-binary check
  doctest-dev                                # unit tests
  libopencv-core-dev libopencv-imgproc-dev   # tests: our resize is checked against OpenCV's
  python3-torch python3-numpy                # tools/convert_weights.py and test fixtures (/usr/bin/python3)
  clang libclang-rt-14-dev llvm              # tools/run_fuzzers.sh: libFuzzer, sanitizer runtimes, llvm-symbolizer
  python3-opencv python3-pil                 # tools/train_demo.py, tools/demo_scenes.py: drawing, crops, JPEG
  python3-skimage mate-backgrounds           # photographs for the generated belt scenes
  slurm-wlm munge                            # the slurm_eval_array test: a one-node Slurm cluster
)
runtime=0 list=0
for arg in "$@"; do
  case "$arg" in
    --runtime) runtime=1 ;;
    --list) list=1 ;;
    *) echo "usage: setup_debian.sh [--runtime] [--list]" >&2; exit 2 ;;
  esac
done
PACKAGES=("${RUNTIME[@]}")
[ "$runtime" = 1 ] || PACKAGES+=("${DEVELOPMENT[@]}")
if [ "$list" = 1 ]; then
  printf '%s\n' "${PACKAGES[@]}"
  exit 0
fi
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
echo "setup: all packages present ($([ "$runtime" = 1 ] && echo "runtime: building and running the engine" || echo "engine, tests and tools"))"
