#!/usr/bin/env bash
# Installs everything the build, the tests and the tools need, from Debian's packages only.
# Run as root (or with sudo). Safe to run again: already-installed packages are kept.
set -euo pipefail
PACKAGES=(
  build-essential cmake pkg-config file      # compiler, build, `file` for the static-binary check
  libgfortran-12-dev                         # libgfortran.a, which the static libopenblas.a needs
  libopenblas-dev                            # baseline GEMM path of the benchmark, and tests
  libstb-dev                                 # stb_image: PNG/JPEG decoding
  doctest-dev                                # unit tests
  libopencv-core-dev libopencv-imgproc-dev   # tests: our resize is checked against OpenCV's
  libopencv-videoio-dev                      # dynamic build: video files, cameras, --visualize OUT.mp4
  python3-torch python3-numpy                # tools/convert_weights.py and test fixtures (/usr/bin/python3)
  clang libclang-rt-14-dev llvm              # tools/run_fuzzers.sh: libFuzzer, sanitizer runtimes, llvm-symbolizer
  python3-opencv python3-pil                 # tools/train_demo.py, tools/demo_scenes.py: drawing, crops, JPEG
  python3-skimage mate-backgrounds           # photographs for the generated belt scenes
)
# With --tests (tools/test.sh): also what only the tests use.
TEST_PACKAGES=(
  slurm-wlm munge                            # the slurm_eval_array test: a one-node Slurm cluster
)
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
if [ "${1:-}" = "--tests" ]; then
  missing=()
  for p in "${TEST_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "installing for the tests: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    # Not fatal: the tests that need them say they are skipped.
    (apt-get update -qq && apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null) ||
      echo "setup: could not install ${missing[*]}: the tests that need them will be skipped"
  fi
fi
echo "setup: all packages present"
