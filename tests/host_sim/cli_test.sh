#!/usr/bin/env bash
# The sma_sim command-line contract (host_sim/main.c's header): every bad
# input ends with exit status 2 and exactly one line on stderr that names
# the problem; nothing is written and no run starts.
set -u
SIM=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0

check_bad() { # name, expected substring, args...
  local name=$1 want=$2
  shift 2
  "$SIM" "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  local lines
  lines=$(wc -l <"$tmp/err")
  if [ "$rc" -eq 2 ] && [ "$lines" -eq 1 ] && grep -qF -- "$want" "$tmp/err"; then
    pass=$((pass + 1))
  else
    fail=$((fail + 1))
    echo "FAIL $name: rc=$rc lines=$lines stderr: $(cat "$tmp/err")"
  fi
}

check_bad unknown-scenario "unknown scenario 'nosuch'" run --scenario nosuch
check_bad unknown-key "force.kq: unknown parameter key" run --scenario fig5.4 --set force.kq=1
check_bad unparsable "force.kp = 'abc': not a number; valid range [0, 1000] W/N" run --scenario fig5.4 --set force.kp=abc
check_bad nan "force.kp = nan: not a finite number; valid range [0, 1000]" run --scenario fig5.4 --set force.kp=nan
check_bad inf "rapid.phi = inf: not a finite number; valid range [0, 57.6] W" run --scenario fig5.4 --set rapid.phi=inf
check_bad negative "force.ti = -0.1: out of range; valid range [0, 100] s" run --scenario fig5.4 --set force.ti=-0.1
check_bad too-big "antioverload.fmax = 12: out of range; valid range [0.1, 9] N" run --scenario fig5.4 --set antioverload.fmax=12
check_bad not-integer "antioverload.mode = 1.5: not a whole number" run --scenario fig5.4 --set antioverload.mode=1.5
check_bad inconsistent "rapid.rt = 95: inconsistent with other parameters; valid range [1, 1000] ohm" run --scenario fig5.4 --set rapid.rt=95
check_bad plant-negative "plant.mass = -1: out of range; valid range [0, 10] kg" run --scenario fig5.4 --set plant.mass=-1
check_bad plant-inconsistent "plant.rhot = 95: inconsistent with other parameters" run --scenario fig5.4 --set plant.rhot=95
check_bad no-equals "--set 'force.kp': expected key=value" run --scenario fig5.4 --set force.kp
check_bad bad-duration "--duration 'x'" run --scenario fig5.4 --duration x
check_bad bad-seed "--seed '-3'" run --scenario fig5.4 --seed -3
check_bad bad-every "--every '0'" run --scenario fig5.4 --every 0
check_bad bad-plant "--plant 'moon'" run --scenario fig5.4 --plant moon
check_bad unknown-option "unknown option '--frobnicate'" run --scenario fig5.4 --frobnicate 1
check_bad unknown-command "unknown command 'fly'" fly
check_bad no-scenario "--scenario NAME is required" run
# replay: one line too (the usage inside it).
check_bad replay-unknown "unknown option '--bogus' (usage: sma_sim replay" replay --bogus x
check_bad replay-no-input "--candump FILE is required (usage: sma_sim replay" replay
check_bad replay-no-value "'--node' needs a value (usage: sma_sim replay" replay --candump x --node

# A fault no tick reaches is a mistake, not a run without it: refused with
# its time and the run's end (--duration's, else the scenario's: fig5.4 18 s).
check_bad fault-past-duration "--fault 'estop@3': 3 s is past the end of the run (2 s, the last tick at 1.9998 s)" run --scenario fig5.4 --duration 2 --fault estop@3
check_bad fault-past-scenario "--fault 'clear@300': 300 s is past the end of the run (18 s," run --scenario fig5.4 --fault estop@1 --fault clear@300
check_bad fault-after-last-tick "--fault 'estop@1.9999': 1.9999 s is past the end" run --scenario fig5.4 --duration 2 --fault estop@1.9999
# ...while the last tick itself takes one (fault 12, ESTOP, in the last row).
if "$SIM" run --scenario fig5.4 --duration 2 --fault estop@1.9998 --csv "$tmp/last.csv" --quiet &&
   tail -1 "$tmp/last.csv" | awk -F, '$1 == "1.9998" && $17 == 12 { ok = 1 } END { exit !ok }'; then
  pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL fault at the last tick: $(tail -1 "$tmp/last.csv" | cut -c1-80)"; fi

# config show/export read an image: a missing one is a mistyped name, not
# a board (nothing created); run --flash boots it as an erased board.
check_bad config-show-missing "config show: --flash $tmp/missing.img: no such file" config show --flash "$tmp/missing.img"
check_bad config-export-missing "config export: --flash $tmp/missing.img: no such file" config export --flash "$tmp/missing.img"
if "$SIM" run --scenario fig5.4 --duration 0.1 --flash "$tmp/missing.img" >"$tmp/out" 2>"$tmp/err" &&
   grep -q "UNCALIBRATED" "$tmp/out" && [ ! -s "$tmp/err" ] && [ ! -e "$tmp/missing.img" ] &&
   "$SIM" run --help | grep -q "does not exist is an erased board"; then
  pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL run --flash MISSING: $(cat "$tmp/out" "$tmp/err" | head -3)"; fi

# --candump-start: epoch seconds with up to 6 decimals, for the log only;
# the log's first frames carry it exactly (host_sim/can_dump.h).
check_bad candump-start-bad "--candump-start '1.5e9': expected epoch seconds with up to 6 decimals" run --scenario fig5.4 --candump "$tmp/s.log" --candump-start 1.5e9
check_bad candump-start-7-decimals "--candump-start '1.0000001'" run --scenario fig5.4 --candump "$tmp/s.log" --candump-start 1.0000001
check_bad candump-start-no-log "--candump-start stamps the candump log: give --candump FILE" run --scenario fig5.4 --candump-start 1700000000
if "$SIM" run --scenario fig5.4 --duration 0.01 --candump "$tmp/s.log" --candump-start 1700000000.25 --quiet &&
   head -1 "$tmp/s.log" | grep -q '^(1700000000\.250000) can0 ' && tail -1 "$tmp/s.log" | grep -q '^(1700000000\.2598'; then
  pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL --candump-start stamps: $(head -1 "$tmp/s.log")"; fi

check_bad no-command "no command (run, calibrate"
check_bad set-too-long "longer than 255 characters" run --scenario fig5.4 --set "force.kp=$(printf '%0300d' 1)"

# --plant and --set are one parser (host_sim/main.c s_model_opt) for run,
# bench and calibrate; sysid has its own. Each command that takes them
# refuses a bad plant, a bad key, a bad value and a missing '=' with exit 2
# and one line naming it, before anything runs or is written.
check_bad bench-bad-plant "--plant 'moon': expected thesis or thermal" bench --plant moon
check_bad bench-unknown-key "force.kq: unknown parameter key" bench --set force.kq=1
check_bad bench-unparsable "force.kp = 'abc': not a number" bench --set force.kp=abc
check_bad bench-no-equals "--set 'force.kp': expected key=value" bench --set force.kp
check_bad calibrate-bad-plant "--plant 'moon': expected thesis or thermal" calibrate --flash "$tmp/cal.img" --plant moon
check_bad calibrate-bad-value "plant.mass = -1: out of range; valid range [0, 10] kg" calibrate --flash "$tmp/cal.img" --set plant.mass=-1
check_bad calibrate-unknown-key "plant.masss: unknown parameter key" calibrate --flash "$tmp/cal.img" --set plant.masss=1
check_bad calibrate-no-equals "--set 'plant.mass': expected key=value" calibrate --flash "$tmp/cal.img" --set plant.mass
check_bad calibrate-board-key "--set force.kp: calibrate takes the bed's keys" calibrate --flash "$tmp/cal.img" --set force.kp=1
if [ -e "$tmp/cal.img" ]; then
  fail=$((fail + 1)); echo "FAIL calibrate bad input wrote $tmp/cal.img"; else pass=$((pass + 1)); fi
check_bad sysid-bad-plant "--plant 'moon': expected thesis or thermal" sysid --scenario fig4.12 --csv "$tmp/sysid.csv" --plant moon
check_bad sysid-unknown-key "force.kq: unknown parameter key" sysid --scenario fig4.12 --csv "$tmp/sysid.csv" --set force.kq=1
check_bad sysid-bad-value "force.kp = 'abc': not a number" sysid --scenario fig4.12 --csv "$tmp/sysid.csv" --set force.kp=abc
check_bad sysid-no-equals "--set 'force.kp': expected key=value" sysid --scenario fig4.12 --csv "$tmp/sysid.csv" --set force.kp
if [ -e "$tmp/sysid.csv" ]; then
  fail=$((fail + 1)); echo "FAIL sysid bad input wrote $tmp/sysid.csv"; else pass=$((pass + 1)); fi

# -h / --help after any command: that command's usage on stdout (first line
# "usage: sma_sim CMD"), nothing on stderr, exit 0 -- also after other
# options, which are not checked then. An option's value is not help:
# "--csv --help" names a file, and the run still needs its --scenario.
check_help() { # name, command, args...
  local name=$1 cmd=$2
  shift 2
  "$SIM" "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  if [ "$rc" -eq 0 ] && [ ! -s "$tmp/err" ] && head -1 "$tmp/out" | grep -q "^usage: sma_sim $cmd\( \|\$\)"; then
    pass=$((pass + 1))
  else
    fail=$((fail + 1))
    echo "FAIL help $name: rc=$rc stdout: $(head -1 "$tmp/out") stderr: $(cat "$tmp/err")"
  fi
}
for cmd in run calibrate config sysid replay list faults params bench; do
  check_help "$cmd --help" "$cmd" "$cmd" --help
  check_help "$cmd -h" "$cmd" "$cmd" -h
done
check_help "run after options" run run --scenario fig5.4 --quiet --set force.kq=1 --help
check_help "calibrate after --dry-run" calibrate calibrate --dry-run --help
check_help "config show --help" config config show --help
check_help "help" run help
check_help "--help" run --help
check_bad help-as-value "--scenario NAME is required" run --csv --help
if "$SIM" help | grep -q '^       sma_sim sysid ' && "$SIM" help | grep -q '^       sma_sim bench '; then
  pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL help lists every command"; fi

# Every subcommand's --help ends with examples, each a sma_sim command line.
for cmd in run calibrate config sysid replay list faults params bench; do
  if "$SIM" "$cmd" --help | awk '/^Examples:$/ {e = 1; next} e && /^  sma_sim / {n++} END {exit n ? 0 : 1}'; then
    pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL $cmd --help: no examples"; fi
done

# --version: the tree's VERSION file, as smactl --version prints it.
want="sma_sim $(cat "$(dirname "$0")/../../VERSION") "
if "$SIM" --version | grep -q "^$want"; then
  pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL --version: $("$SIM" --version 2>&1) (want $want...)"; fi

# A CSV that cannot be written fails before the run starts: quickly, even
# for a simulated hour, and without output on stdout.
start=$(date +%s%N)
check_bad csv-unwritable "--csv $tmp/nodir/x.csv: cannot write" run --scenario fig6.22 --duration 3600 --csv "$tmp/nodir/x.csv"
elapsed_ms=$(( ($(date +%s%N) - start) / 1000000 ))
if [ -s "$tmp/out" ] || [ "$elapsed_ms" -gt 2000 ]; then
  fail=$((fail + 1)); echo "FAIL csv-unwritable ran anyway (${elapsed_ms} ms, stdout $(wc -c <"$tmp/out") bytes)"
else
  pass=$((pass + 1))
fi

# A scenario file with a bad line names the file and line.
printf 'name = bad\nmode = diff\nduration = 1\nref 0 hold 1\nset force.kp = 5000\n' >"$tmp/bad.scn"
check_bad scenario-bad-set "bad.scn: force.kp = 5000: out of range" run --scenario "$tmp/bad.scn"
printf 'name = bad\nmode = diff\nduration = 1\nref 0 jump 1\n' >"$tmp/bad2.scn"
check_bad scenario-bad-kind "bad2.scn:4: unknown segment kind 'jump'" run --scenario "$tmp/bad2.scn"

printf 'name = bad\nmode = single\nduration = 1\nref 0 hold 1\nchange 0.5 force.ti = 1e-9\n' >"$tmp/bad3.scn"
check_bad scenario-bad-change "change at 0.5 s: force.ti = 1e-09: inconsistent with other parameters" run --scenario "$tmp/bad3.scn"
# ctl.rate_hz is boot-time: a later change must also fit the running rate
# (force.td = 0.1 s fits 1 kHz, kd 7000, not the running 5 kHz, kd 35000).
printf 'name = bad\nmode = single\nduration = 1\nref 0 hold 1\nchange 0.2 ctl.rate_hz = 1000\nchange 0.5 force.td = 0.1\n' >"$tmp/bad7.scn"
check_bad scenario-change-running-rate "change at 0.5 s: force.td = 0.1: inconsistent with other parameters" run --scenario "$tmp/bad7.scn"
printf 'name = bad\nmode = single\nduration = 1\nref 0 hold 1\nchange 0.5 plant.k = 2\n' >"$tmp/bad4.scn"
check_bad scenario-change-plant "plant.k: unknown controller parameter key" run --scenario "$tmp/bad4.scn"

# board_wave: a malformed line names file and line; values the generator
# cannot hold are refused before the run.
printf 'name = bad\nmode = single\nduration = 1\nref 0 hold 1\nboard_wave = sine 0.2 1.0 0\n' >"$tmp/bad5.scn"
check_bad scenario-bad-board-wave "bad5.scn:5: board_wave: expected 'step|ramp|sine|trapezoid AMP OFF PERIOD_S'" run --scenario "$tmp/bad5.scn"
printf 'name = bad\nmode = single\nduration = 1\nref 0 hold 1\nboard_wave = sine 600 1.0 1\n' >"$tmp/bad6.scn"
check_bad scenario-board-wave-range "board_wave: amplitude or offset beyond +-512" run --scenario "$tmp/bad6.scn"

# The board's generator playing the fig. 5.7 sine tracks as the scenario's
# own sine does (thesis 5.2.3: error < 1 mN): the run summary compares the
# measurement with the generator's reference, and the logged f_ref stays
# within the program's 1 +- 0.2 N (plus Q22 rounding) and reaches its crest.
printf 'name = wave\nmode = single\nduration = 3\nsettle = 0.5\nset plant.pulley = 0\nref 0 hold 1\nboard_wave = sine 0.2 1.0 1.0\n' >"$tmp/wave.scn"
if "$SIM" run --scenario "$tmp/wave.scn" --csv "$tmp/wave.csv" >"$tmp/wave.out" 2>&1 &&
   awk '/^# tracking/ { v = $(NF-5); u = $(NF-4); ok = (u == "mN" && v + 0 < 1.0) } END { exit !ok }' "$tmp/wave.out" &&
   awk -F, 'NR > 1 && ($3 > 1.2000001 || $3 < 0.7999999) { bad = 1 } NR > 1 && $3 > 1.19 { hi = 1 } END { exit bad || !hi }' "$tmp/wave.csv"; then
  pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL board-wave: $(grep tracking "$tmp/wave.out")"; fi

# Good paths: list names every scenario file, params lists every key.
nscn=$(ls "$SMA_SCENARIO_DIR"/*.scn | wc -l)
if "$SIM" list >"$tmp/list" && [ "$(wc -l <"$tmp/list")" -eq "$nscn" ] && ! grep -q invalid "$tmp/list"; then
  pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL list: $(head -3 "$tmp/list")"; fi
if "$SIM" params >"$tmp/params" && grep -q '^force.kp  *70 ' "$tmp/params" && grep -q '^sensor.noise ' "$tmp/params"; then
  pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL params"; fi

# Determinism: the same seed gives the same CSV byte for byte, another seed
# another one (noise on), and --every N keeps every N-th row.
"$SIM" run --scenario fig5.7 --duration 1 --set sensor.noise=0.002 --seed 7 --csv "$tmp/a.csv" --quiet
"$SIM" run --scenario fig5.7 --duration 1 --set sensor.noise=0.002 --seed 7 --csv "$tmp/b.csv" --quiet
"$SIM" run --scenario fig5.7 --duration 1 --set sensor.noise=0.002 --seed 8 --csv "$tmp/c.csv" --quiet
"$SIM" run --scenario fig5.7 --duration 1 --every 10 --csv "$tmp/d.csv" --quiet
if cmp -s "$tmp/a.csv" "$tmp/b.csv" && ! cmp -s "$tmp/a.csv" "$tmp/c.csv"; then
  pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL seed determinism"; fi
# 1 s at 5 kHz = 5000 ticks; every 10th -> 500 rows plus the header.
if [ "$(wc -l <"$tmp/a.csv")" -eq 5001 ] && [ "$(wc -l <"$tmp/d.csv")" -eq 501 ] &&
   head -1 "$tmp/a.csv" | grep -q '^t_s,mode,f_ref_n,theta_ref_deg,f_l_n,f_r_n,fm_l_n,fm_r_n,f_diff_n,p_l_w,p_r_w,i_l_a,i_r_a,r_l_ohm,r_r_ohm,theta_deg,fault'; then
  pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL csv rows/header"; fi

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
