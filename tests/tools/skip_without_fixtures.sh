# Sourced by the test scripts that need the shared fixtures ($fx):
#   . "$(dirname "$0")/skip_without_fixtures.sh" PATH_UNDER_FX
# exits 77 (CTest's skip code) when that path is missing, or 1 when EXOT_REQUIRE_FIXTURES=1 (CI).
if [ ! -e "$1" ]; then
  if [ "${EXOT_REQUIRE_FIXTURES:-0}" = 1 ]; then echo "fixtures missing at $fx" >&2; exit 1; fi
  echo "skipped: shared fixtures not found at $fx"; exit 77
fi
