#!/usr/bin/env bash
# Builds the ROS-free core and test/mpc/test_kkt_solver_choice.cpp alone (test/build/
# no_hsl_loader/CMakeLists.txt) against a copy of Ipopt's headers without HSLLoader.h, as with
# Ipopt >= 3.13, and runs the test: CMake must say that the ldl solver is left out, the library
# must not reference the HSL loader, and the closed loop must solve with MUMPS.
#
#   test/build/no_hsl_loader.sh [RESULT.xml]     (JUnit result; scripts/test runs it this way)
set -uo pipefail
PKG="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
RESULT="${1:-}"
TMP="$(mktemp -d -t auv_docking_no_hsl.XXXXXX)"
trap 'rm -rf "$TMP"' EXIT
LOG="$TMP/log.txt"

fail() {
  echo "[no_hsl_loader] FAILED: $1" >&2
  tail -40 "$LOG" >&2
  if [ -n "$RESULT" ]; then
    mkdir -p "$(dirname "$RESULT")"
    local msg
    msg="$(printf '%s\n' "$1"; tail -40 "$LOG" | sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g')"
    cat > "$RESULT" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<testsuite name="NoHslLoaderBuild" tests="1" failures="1" errors="0">
  <testcase classname="NoHslLoaderBuild" name="BuildsAndSolvesWithMumps">
    <failure message="$(printf '%s' "$1" | sed -e 's/&/\&amp;/g' -e 's/"/\&quot;/g' -e 's/</\&lt;/g')">$msg</failure>
  </testcase>
</testsuite>
XML
  fi
  exit 1
}

INC="$(pkg-config --cflags-only-I ipopt | sed -e 's/^-I//' -e 's/ .*//')"
[ -f "$INC/IpTNLP.hpp" ] || fail "Ipopt's headers not found (pkg-config ipopt: '$INC')"
cp -r "$INC" "$TMP/ipopt_include" || fail "copying $INC"
rm -f "$TMP/ipopt_include/HSLLoader.h"
echo "[no_hsl_loader] Ipopt headers: $INC without HSLLoader.h" | tee "$LOG"

cmake -S "$PKG/test/build/no_hsl_loader" -B "$TMP/build" -DCMAKE_BUILD_TYPE=Release \
  -DIPOPT_INCLUDE_DIR="$TMP/ipopt_include" >> "$LOG" 2>&1 || fail "CMake configure"
tr -s " \n" " " < "$LOG" | grep -q "has no HSLLoader.h" || fail "CMake did not say that the ldl solver is left out"
echo "[no_hsl_loader] configured; building (2 jobs)"
make -C "$TMP/build" -j2 test_kkt_solver_choice >> "$LOG" 2>&1 || fail "build"
if nm -C "$TMP/build/libcore_mpc.a" | grep -q "LSL_"; then
  fail "libcore_mpc.a references Ipopt's HSL loader (LSL_*)"
fi
echo "[no_hsl_loader] built; running test_kkt_solver_choice"
args=()
[ -n "$RESULT" ] && args+=("--gtest_output=xml:$RESULT")
(cd "$PKG" && "$TMP/build/test_kkt_solver_choice" "${args[@]+"${args[@]}"}") 2>&1 | tee -a "$LOG"
rc="${PIPESTATUS[0]}"
[ "$rc" -eq 0 ] || { [ -n "$RESULT" ] && [ -f "$RESULT" ] && exit "$rc"; fail "test_kkt_solver_choice exited $rc"; }
echo "[no_hsl_loader] passed"
