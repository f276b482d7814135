#!/usr/bin/env bash
# Fuzzing (docs/fuzzing.md): builds the libFuzzer targets of tests/fuzz with
# clang (ASan + UBSan, -fno-sanitize-recover=all) and runs each from its seed
# corpus for a fixed number of executions. Exits non-zero on any crash,
# sanitizer report, invariant violation, timeout or out-of-memory; the input
# that caused it is saved under $SMA_FUZZ_DIR/artifacts/<target>/.
#
# Usage: tools/fuzz.sh            CI run: SMA_FUZZ_RUNS executions per target
#        tools/fuzz.sh --long     documented long run: SMA_FUZZ_TIME s per target
# Environment:
#   SMA_FUZZ_DIR      build and work directory (default build/fuzz)
#   SMA_FUZZ_RUNS     executions per target, CI run (default 1000000)
#   SMA_FUZZ_TIME     seconds per target, --long (default 3600)
#   SMA_FUZZ_JOBS     targets run at the same time (default: cores, at most 3)
#   SMA_FUZZ_SEED     libFuzzer random seed (default 1: the CI run repeats)
#   SMA_FUZZ_TARGETS  subset, e.g. "can_rx param" (default all four)
#   SMA_FUZZ_STRICT   1: also check the invariants of reported, unfixed bugs
set -euo pipefail
cd "$(dirname "$0")/.."

mode=ci
case "${1:-}" in
  "") ;;
  --long) mode=long ;;
  -h|--help) sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
  *) echo "fuzz.sh: unknown argument '$1' (expected --long or nothing)" >&2; exit 2 ;;
esac

dir=${SMA_FUZZ_DIR:-build/fuzz}
runs=${SMA_FUZZ_RUNS:-1000000}
secs=${SMA_FUZZ_TIME:-3600}
seed=${SMA_FUZZ_SEED:-1}
strict=${SMA_FUZZ_STRICT:-0}
# Slowest first, so that with two at a time the other two share a core.
targets=${SMA_FUZZ_TARGETS:-"cfg_store replay_rx can_rx param"}
ncpu=$(nproc 2>/dev/null || echo 2)
jobs=${SMA_FUZZ_JOBS:-$(( ncpu < 3 ? ncpu : 3 ))}
for v in runs secs seed jobs; do
  case "${!v}" in
    ''|*[!0-9]*) echo "fuzz.sh: SMA_FUZZ_${v^^} must be a whole number, got '${!v}'" >&2; exit 2 ;;
  esac
done
[ "$jobs" -ge 1 ] || jobs=1
case "$strict" in 0|1) ;; *) echo "fuzz.sh: SMA_FUZZ_STRICT must be 0 or 1, got '$strict'" >&2; exit 2 ;; esac
for t in $targets; do
  case "$t" in can_rx|param|cfg_store|replay_rx) ;;
    *) echo "fuzz.sh: unknown target '$t' (can_rx, param, cfg_store, replay_rx)" >&2; exit 2 ;;
  esac
done

# libFuzzer's runtime comes with clang's compiler-rt (Debian 12: package
# libclang-rt-14-dev, which package clang does not pull in by itself).
if ! command -v clang >/dev/null 2>&1; then
  echo "fuzz.sh: clang not found: install the Debian package 'clang' (apt-get install clang libclang-rt-14-dev)" >&2
  exit 1
fi
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
printf 'int LLVMFuzzerTestOneInput(const unsigned char *d, unsigned long n);\nint LLVMFuzzerTestOneInput(const unsigned char *d, unsigned long n) { (void)d; (void)n; return 0; }\n' > "$probe/p.c"
if ! clang -fsanitize=fuzzer,address,undefined "$probe/p.c" -o "$probe/p" 2>"$probe/err"; then
  echo "fuzz.sh: clang cannot link -fsanitize=fuzzer (libFuzzer runtime missing): install the Debian package 'libclang-rt-14-dev' (the clang version's libclang-rt-N-dev)" >&2
  sed 's/^/  /' "$probe/err" | head -5 >&2
  exit 1
fi

echo "== fuzz: build ($dir, clang $(clang -dumpversion), strict=$strict)"
cmake -S tests/fuzz -B "$dir" -DCMAKE_C_COMPILER=clang -DFZ_STRICT=$([ "$strict" = 1 ] && echo ON || echo OFF) >/dev/null
cmake --build "$dir" -j"$ncpu" >/dev/null

# Longest input per target: a few CAN frames (an FD frame is 67 bytes); 20
# parameter requests; two records of the whole table (58 pairs: 488 bytes
# each) and room to grow; the replay stream's seed (60 ticks: a parameter
# set, a keyframe, 20 sample frames, 2.3 kB) and room to grow.
declare -A maxlen=([can_rx]=512 [param]=160 [cfg_store]=1200 [replay_rx]=4096)

run_one() {
  local t=$1 log=$dir/log/$1.txt
  local corpus=$dir/corpus/$t art=$dir/artifacts/$t/
  if [ "$mode" = ci ]; then rm -rf "$corpus"; fi   # the CI run starts from the seeds only
  rm -rf "$art"
  mkdir -p "$corpus" "$art"
  local limit=(-runs="$runs")
  [ "$mode" = long ] && limit=(-max_total_time="$secs")
  local t0=$SECONDS rc=0
  "$dir/fuzz_$t" "${limit[@]}" -seed="$seed" -max_len="${maxlen[$t]}" -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$art" \
    "$corpus" "$dir/seeds/$t" >"$log" 2>&1 || rc=$?
  echo "$rc $((SECONDS - t0))" >"$dir/log/$t.rc"
}

mkdir -p "$dir/log"
rm -f "$dir"/log/*.rc
if [ "$mode" = ci ]; then
  echo "== fuzz: $runs executions per target ($targets), $jobs at a time, seed $seed"
else
  echo "== fuzz: long run, $secs s per target ($targets), $jobs at a time, seed $seed"
fi
pending=($targets)
running=()
t_start=$SECONDS
last=$SECONDS
while [ "${#pending[@]}" -gt 0 ] || [ "${#running[@]}" -gt 0 ]; do
  still=()
  for t in "${running[@]}"; do
    [ -f "$dir/log/$t.rc" ] || still+=("$t")
  done
  running=("${still[@]}")
  while [ "${#running[@]}" -lt "$jobs" ] && [ "${#pending[@]}" -gt 0 ]; do
    t=${pending[0]}
    pending=("${pending[@]:1}")
    run_one "$t" &
    running+=("$t")
  done
  sleep 1
  if [ $((SECONDS - last)) -ge 30 ] && [ "${#running[@]}" -gt 0 ]; then
    last=$SECONDS
    for t in "${running[@]}"; do
      # libFuzzer's latest status line: #executions, coverage, exec/s
      s=$(grep -aoE '^#[0-9]+[[:space:]]+(pulse|NEW|REDUCE|INITED).*exec/s: [0-9]+' "$dir/log/$t.txt" 2>/dev/null | tail -1 || true)
      echo "   $t: $((SECONDS - t_start)) s: ${s:-starting}"
    done
  fi
done
wait

fail=0
total_exec=0
printf '%-10s %12s %9s %7s %7s  %s\n' target executions exec/s time corpus result
for t in $targets; do
  read -r rc el <"$dir/log/$t.rc"
  log=$dir/log/$t.txt
  ex=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  eps=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  corp=$(ls "$dir/corpus/$t" 2>/dev/null | wc -l)
  res=ok
  if [ "$rc" -ne 0 ]; then res="FAILED (exit $rc)"; fail=1; fi
  if [ "$mode" = ci ] && [ "$rc" -eq 0 ] && [ "${ex:-0}" -lt "$runs" ]; then
    res="FAILED (only ${ex:-0} executions)"; fail=1
  fi
  total_exec=$(( total_exec + ${ex:-0} ))
  printf '%-10s %12s %9s %6ss %7s  %s\n' "$t" "${ex:-?}" "${eps:-?}" "$el" "$corp" "$res"
done
echo "fuzz: $total_exec executions in $((SECONDS - t_start)) s wall"
if [ "$fail" -ne 0 ]; then
  for t in $targets; do
    read -r rc el <"$dir/log/$t.rc"
    [ "$rc" -eq 0 ] && continue
    echo "---- $t (log $dir/log/$t.txt):"
    grep -aE 'invariant violated|ERROR: |SUMMARY: |runtime error|Test unit written' "$dir/log/$t.txt" | head -10
    for a in "$dir/artifacts/$t/"*; do
      [ -f "$a" ] && echo "   reproduce: $dir/fuzz_$t $a"
    done
  done
  echo "fuzz: FAILED" >&2
  exit 1
fi
echo "fuzz: OK, no crash, sanitizer report or invariant violation"
