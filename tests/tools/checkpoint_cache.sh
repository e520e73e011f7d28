# Sourced by the test-setup scripts that write checkpoints into the build tree:
#   . "$(dirname "$0")/checkpoint_cache.sh" SOURCE_DIR
# sets $fx (the shared fixtures) and $py, and defines the two steps they share; each writes to a
# .tmp file and renames it, so a setup cut short never leaves a half-written file behind.
src_dir=$1
fx=${EXOT_FIXTURES:-$src_dir/../shared/fixtures}
py=${EXOT_PYTHON:-/usr/bin/python3}

# seeded_checkpoint MANIFEST OUT_PTH: the fixtures' generator at seed 1 for MANIFEST (relative to
# $fx), unless OUT_PTH exists.
seeded_checkpoint() {
  [ -f "$2" ] && return 0
  "$py" "$fx/gen_weights.py" --manifest "$fx/$1" --seed 1 --out "$2.tmp" >&2
  mv "$2.tmp" "$2"
}

# converted PTH OUT_EXOT [CONVERTER FLAGS...]: our converter, unless OUT_EXOT is newer than the
# converter and the architecture table it reads.
converted() {
  local pth=$1 exot=$2; shift 2
  if [ ! -f "$exot" ] || [ "$src_dir/tools/convert_weights.py" -nt "$exot" ] || [ "$src_dir/tools/exot_arch.py" -nt "$exot" ]; then
    "$py" "$src_dir/tools/convert_weights.py" "$pth" -o "$exot.tmp" --quiet "$@"
    mv "$exot.tmp" "$exot"
  fi
}
