#!/usr/bin/env bash
# Static analysis.
#  1. The control core and the configuration store: cppcheck (warning,
#     style, performance, portability) and clang-tidy (.clang-tidy). Zero
#     findings is the bar.
#  2. MISRA C:2012 (cppcheck's misra addon) on the control core and hal/:
#     every finding must fall under a deviation in tools/misra_deviations.txt
#     (rule, file, maximum count; the arguments are in docs/misra.md). A rule
#     not listed for a file, or more findings than its count, fails.
# Exits non-zero on any failure.
# Usage: tools/lint.sh [BUILD_DIR]   (a configured build with compile_commands.json)
#        tools/lint.sh --misra-update
#            rewrite the counts in tools/misra_deviations.txt from the
#            present findings, for rules that already have a deviation
#            (a new rule still needs its argument in docs/misra.md first).
# SMA_PYTHON: the interpreter for the misra addon (default python3).
set -euo pipefail
cd "$(dirname "$0")/.."
update=0
if [ "${1:-}" = "--misra-update" ]; then
  update=1
  shift
fi
case "${1:-}" in
  -*) echo "lint: unknown option '$1' (usage: tools/lint.sh [BUILD_DIR] | --misra-update)" >&2
      exit 2 ;;
esac
build=${1:-build/host}
py=${SMA_PYTHON:-python3}
devs=tools/misra_deviations.txt
jobs=$(nproc 2>/dev/null || echo 2)
for tool in cppcheck clang-tidy "$py"; do
  command -v "$tool" >/dev/null || { echo "lint: $tool not found (tools/setup.sh installs it)" >&2; exit 2; }
done
[ -f "$devs" ] || { echo "lint: $devs missing" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

status=0
if [ "$update" -eq 0 ]; then
  srcs=(firmware/core/*.c firmware/config/*.c)
  echo "== cppcheck ${#srcs[@]} files"
  cppcheck --enable=warning,style,performance,portability --std=c11 --error-exitcode=1 \
    --inline-suppr --quiet -j"$jobs" --cppcheck-build-dir="$tmp" \
    -I firmware/core -I firmware/config -I hal/include -I hal/stm32g4 "${srcs[@]}" || status=1
  echo "== clang-tidy ${#srcs[@]} files"
  if [ ! -f "$build/compile_commands.json" ]; then
    echo "lint: $build/compile_commands.json missing (configure a build first)" >&2
    exit 2
  fi
  out=$(clang-tidy -p "$build" --quiet "${srcs[@]}" 2>/dev/null || true)
  [ -n "$out" ] && printf '%s\n' "$out"
  # Count findings rather than trust the exit status with --quiet.
  n=$(printf '%s\n' "$out" | grep -cE "(warning|error):" || true)
  echo "lint: cppcheck + clang-tidy: $n clang-tidy findings"
  [ "$n" -eq 0 ] || status=1
fi

# MISRA on the code the board runs: the control core and the reference
# board's HAL port. hal/sim is host_sim's port (POSIX files, a process's
# queues), host code like host_sim, and defines the same HAL functions, so
# it is not analysed with hal/stm32g4 (rule 8.6 would see two definitions).
msrcs=(firmware/core/*.c hal/stm32g4/*.c)
echo "== cppcheck MISRA C:2012 addon, ${#msrcs[@]} files (firmware/core, hal/stm32g4, hal/include)"
mkdir -p "$tmp/misra"
cppcheck --addon=misra --addon-python="$(command -v "$py")" --std=c11 --quiet \
  -j"$jobs" --cppcheck-build-dir="$tmp/misra" --template='{file}:{line}:{id}' \
  -I firmware/core -I hal/include -I hal/stm32g4 \
  "${msrcs[@]}" 2>"$tmp/misra.raw" || true
# One finding per file, line and rule (a header is seen from several files).
grep -E '^[^:]+:[0-9]+:[A-Za-z0-9_.-]+$' "$tmp/misra.raw" | sed 's|^\./||' | sort -u \
  | grep -E '^(firmware/core|hal)/' >"$tmp/misra.txt" || true
other=$(grep -vE '^[^:]+:[0-9]+:[A-Za-z0-9_.-]+$' "$tmp/misra.raw" || true)
if [ -n "$other" ]; then
  # Anything that is not a finding line is cppcheck itself failing.
  printf '%s\n' "$other" >&2
  echo "lint: cppcheck MISRA run reported errors (above)" >&2
  exit 1
fi
notmisra=$(grep -v ':misra-c2012-' "$tmp/misra.txt" || true)
if [ -n "$notmisra" ]; then
  printf '%s\n' "$notmisra"
  echo "lint: cppcheck findings outside MISRA in firmware/core or hal (above)"
  status=1
fi

if [ "$update" -eq 1 ]; then
  # Keep the header comment and the rule set; counts from the findings.
  awk -F: -v devs="$devs" '
    BEGIN {
      while ((getline l < devs) > 0) {
        if (l ~ /^[[:space:]]*(#|$)/) { hdr = hdr l "\n"; continue }
        split(l, f, /[[:space:]]+/); known[f[1]] = 1
      }
    }
    { sub(/^misra-c2012-/, "", $3); n[$3 " " $1]++; r[$3] = 1 }
    END {
      printf "%s", hdr > devs ".new"
      bad = 0
      for (k in n) {
        split(k, f, " ")
        if (!(f[1] in known)) { printf "lint: rule %s (%s) has no deviation; argue it in docs/misra.md and add it by hand\n", f[1], f[2]; bad = 1 }
        else printf "%-6s %-36s %d\n", f[1], f[2], n[k] | "sort -k1,1V -k2,2 > \"" devs ".sorted\""
      }
      exit bad
    }' "$tmp/misra.txt" || status=1
  if [ "$status" -eq 0 ]; then
    cat "$devs.sorted" >>"$devs.new" && mv "$devs.new" "$devs"
    echo "lint: $devs rewritten ($(wc -l <"$devs.sorted") rule/file entries)"
  fi
  rm -f "$devs.new" "$devs.sorted"
  exit "$status"
fi

# Check every rule/file count against its deviation.
awk -F: -v devs="$devs" '
  BEGIN {
    while ((getline l < devs) > 0) {
      if (l ~ /^[[:space:]]*(#|$)/) continue
      split(l, f, /[[:space:]]+/)
      if (f[3] !~ /^[0-9]+$/) { printf "lint: %s: bad line \"%s\" (expected: RULE FILE MAX)\n", devs, l; bad = 1; continue }
      max[f[1] " " f[2]] = f[3]; ndev++
    }
  }
  {
    rule = $3; sub(/^misra-c2012-/, "", rule)
    k = rule " " $1; n[k]++; at[k] = at[k] " " $2; total++
  }
  END {
    for (k in n) {
      split(k, f, " ")
      if (!(k in max)) {
        printf "lint: MISRA rule %s in %s: %d finding(s) at line(s)%s; no deviation in %s (fix the code, or argue it in docs/misra.md)\n", f[1], f[2], n[k], at[k], devs
        bad = 1
      } else if (n[k] > max[k]) {
        printf "lint: MISRA rule %s in %s: %d findings, the deviation allows %d (lines%s)\n", f[1], f[2], n[k], max[k], at[k]
        bad = 1
      }
    }
    for (k in max) {
      if (n[k] < max[k]) {
        split(k, f, " ")
        printf "lint: note: rule %s in %s is down to %d of %d: lower it (tools/lint.sh --misra-update)\n", f[1], f[2], n[k] + 0, max[k]
      }
    }
    printf "lint: MISRA: %d findings in firmware/core and hal, %d rule/file deviations, %s\n", total, ndev, bad ? "FAILED" : "all within their deviations"
    exit bad
  }' "$tmp/misra.txt" || status=1
exit "$status"
