#!/usr/bin/env bash
# The static binary: `file` says statically linked, `ldd` finds no dynamic dependencies, and
# it tracks data/demo_clip with a model (JSON lines, one per frame).
# Usage: check_static_binary.sh EXOT_BINARY MODEL.exot FRAMES_DIR
set -euo pipefail
bin=$1; model=$2; frames=$3
info=$(file -L "$bin")
echo "$info"
echo "$info" | grep -q "statically linked" || { echo "not statically linked: $bin"; exit 1; }
deps=$(ldd "$bin" 2>&1 || true)
echo "ldd: $deps"
echo "$deps" | grep -q "not a dynamic executable" || { echo "ldd found dynamic dependencies"; exit 1; }
n=$(ls "$frames" | grep -c -i -E '\.(png|jpe?g)$')
lines=$("$bin" track --weights "$model" --frames "$frames" --jsonl --threads 2 2>/dev/null | grep -c '^{"frame":')
[ "$lines" = "$n" ] || { echo "tracked $lines of $n frames"; exit 1; }
# What the static build lacks says so clearly.
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
echo x >"$tmp/clip.mp4"
if msg=$("$bin" track --weights "$model" --frames "$tmp/clip.mp4" --init 1,1,5,5 --jsonl 2>&1); then
  echo "a video file was accepted by the static binary"; exit 1
fi
echo "$msg" | grep -q "video files need the dynamic build" || { echo "unclear message: $msg"; exit 1; }
echo "static binary: ok ($n frames tracked)"
