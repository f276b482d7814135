#!/usr/bin/env bash
# Fingerprint of what sma_sim writes: the SHA-256 of the CSV and the
# candump log of every scenario (sma_sim list) on both plants, with the
# default streams and with the replay stream (tlm_raw=1, keyframes). Two
# trees that print the same fingerprint behave the same on every scenario.
#   tools/neutral.sh SMA_SIM [OUT]   one "scenario plant streams csv log log-no-uptime" line
#                                    each, to OUT (default stdout)
# A refactor is behaviour-neutral when the fingerprints of the tree before
# and after are byte-identical (diff prints nothing).
set -euo pipefail
# The logs' stamps are epoch time from the run's start (host_sim/can_dump.h),
# by default the wall clock: a fixed start keeps them comparable.
START=1700000000.000000
# The candump log with the heartbeat's uptime (bytes 4-6 of function 1,
# docs/protocol.md) blanked: the same run on a board booted earlier.
mask_uptime() {
    perl -pe 'if (/^\S+ \S+ ([0-9A-F]{3})#/ && (hex($1) >> 5) == 1) { s/^(\S+ \S+ [0-9A-F]{3}#[0-9A-F]{8})[0-9A-F]{6}/${1}xxxxxx/ }'
}
sim=${1:?usage: tools/neutral.sh SMA_SIM [OUT]}
out=${2:-/dev/stdout}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
scns=$("$sim" list | awk '{print $1}')
n=$(printf '%s\n' "$scns" | wc -l)
i=0
: > "$tmp/fp"
for s in $scns; do
    i=$((i + 1))
    printf '\r%s %d/%d' "$s" "$i" "$n" >&2
    for plant in thesis thermal; do
        for streams in default tlm_fd=0,tlm_raw=1; do
            args=(run --scenario "$s" --plant "$plant" --quiet --csv "$tmp/c" --candump "$tmp/l"
                  --candump-start "$START")
            [ "$streams" = default ] || args+=(--stream "$streams")
            "$sim" "${args[@]}" > /dev/null
            printf '%s %s %s %s %s %s\n' "$s" "$plant" "$streams" \
                "$(sha256sum < "$tmp/c" | cut -c1-16)" "$(sha256sum < "$tmp/l" | cut -c1-16)" \
                "$(mask_uptime < "$tmp/l" | sha256sum | cut -c1-16)" >> "$tmp/fp"
        done
    done
done
printf '\n' >&2
cp "$tmp/fp" "$out"
