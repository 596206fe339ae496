#!/usr/bin/env bash
# check_format_test.sh REPO MODE - ctest format.MODE:
#   tree               scripts/check-format passes on REPO;
#   misformatted_fails on a copy of the tree (no git) with two files put out of format it fails with
#                      status 1 naming exactly those two files, and --fix makes the copy pass again.
set -euo pipefail
repo="$1" mode="$2"
check="$repo/scripts/check-format"
fail() { echo "FAIL: $*" >&2; exit 1; }
case "$mode" in
  tree)
    "$check" --root "$repo"
    ;;
  misformatted_fails)
    work=$(mktemp -d)
    trap 'rm -rf "$work"' EXIT
    cp -r "$repo/firmware" "$repo/sim" "$repo/.clang-format" "$work/"
    "$check" --root "$work" >/dev/null || fail "the unmodified copy does not pass"
    echo 'int  misindented ;' >>"$work/firmware/control/pid.hpp"
    printf 'void too_long() { int a = 1; int b = 2; int c = 3; int d = 4; int e = 5; int f = 6; int g = 7; int h = 8; int i = 9; }\n' \
      >>"$work/sim/src/plant.cpp"
    status=0
    out=$("$check" --root "$work" 2>&1) || status=$?
    echo "$out"
    [ "$status" -eq 1 ] || fail "check-format returned $status on misformatted files, expected 1"
    listed=$(printf '%s\n' "$out" | grep '^not formatted: ' | sed 's/^not formatted: //; s/:.*//' | sort | tr '\n' ' ')
    [ "$listed" = "firmware/control/pid.hpp sim/src/plant.cpp " ] || fail "listed '$listed', expected the two planted files"
    "$check" --root "$work" --fix >/dev/null
    "$check" --root "$work" >/dev/null || fail "--fix did not make the copy pass"
    ;;
  *) fail "unknown mode $mode" ;;
esac
