#!/usr/bin/env bash
# Static analysis of the control core and the configuration store:
# cppcheck (warning, style, performance, portability) and clang-tidy
# (.clang-tidy). Zero findings is the bar; exits non-zero on any.
# Usage: tools/lint.sh BUILD_DIR   (a configured build with compile_commands.json)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/host}
srcs=(firmware/core/*.c firmware/config/*.c)
echo "== cppcheck ${#srcs[@]} files"
cppcheck --enable=warning,style,performance,portability --std=c11 --error-exitcode=1 \
  --inline-suppr --quiet -I firmware/core -I firmware/config -I hal/include "${srcs[@]}"
echo "== clang-tidy ${#srcs[@]} files"
out=$(clang-tidy -p "$build" --quiet "${srcs[@]}" 2>/dev/null || true)
[ -n "$out" ] && printf '%s\n' "$out"
# Count findings rather than trust the exit status with --quiet.
n=$(printf '%s\n' "$out" | grep -cE "(warning|error):" || true)
echo "lint: $n findings"
[ "$n" -eq 0 ]
