#!/usr/bin/env bash
# The DEM benchmark side by side with LIGGGHTS on this machine, in one go (`make bench-dem`):
# ROUNDS rounds (default 3), each LIGGGHTS on bench/liggghts-bed.in, then
# `sandswim sim bench` on one thread and on two, one after the other so the machine's drift
# touches all three alike, and last two one-thread runs at once: what the machine itself gives
# two independent jobs on its two cores (their summed rate over one alone), the ceiling a
# two-thread speed-up meets here. Prints a markdown table of particle-steps/s, our speed over
# LIGGGHTS' on one thread, our two-thread speed-up and that ceiling, and the medians.
#
# Environment: ROUNDS, LIGGGHTS_IN (the LIGGGHTS input), SANDSWIM (our binary).
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${ROUNDS:-3}
input=${LIGGGHTS_IN:-bench/liggghts-bed.in}
sandswim=${SANDSWIM:-./target/release/sandswim}
[ -f "$input" ] || { echo "bench-dem: $input: no such LIGGGHTS input (set LIGGGHTS_IN)" >&2; exit 2; }
[ -x "$sandswim" ] || { echo "bench-dem: $sandswim: not built (cargo build --release)" >&2; exit 2; }
if ! command -v liggghts >/dev/null; then
    echo "bench-dem: installing LIGGGHTS (Debian's liggghts package)"
    if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi
    $sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends liggghts
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$input" "$work/bed.in"

# LIGGGHTS' rate from its last "Loop time of T on 1 procs for S steps with N atoms".
liggghts_rate() {
    (cd "$work" && liggghts -in bed.in -log none -screen screen.txt >/dev/null) || { echo "bench-dem: liggghts failed; its output is in $work/screen.txt" >&2; exit 1; }
    awk '/^Loop time of/ { t = $4; s = $9; n = $12 } END { if (t == "") exit 1; printf "%.0f\n", n * s / t }' "$work/screen.txt" \
        || { echo "bench-dem: no \"Loop time\" line in LIGGGHTS' output" >&2; exit 1; }
}
ours() {
    local rate
    rate=$("$sandswim" --threads "$1" sim bench --particles 29184 --steps 4000 --threads "$1" | tail -1)
    case $rate in particle_steps_per_s=*) echo "${rate#particle_steps_per_s=}" ;; *) echo "bench-dem: sandswim's last line was: $rate" >&2; exit 1 ;; esac
}
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

echo "DEM benchmark bed (29 184 spheres, 4000 steps settled, 4000 timed), $rounds rounds, $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores"
echo
echo "| round | LIGGGHTS (M/s) | ours, 1 thread (M/s) | / LIGGGHTS | ours, 2 threads (M/s) | 2 threads / 1 | two 1-thread runs at once / 1 |"
echo "|---|---|---|---|---|---|---|"
: > "$work/ratios"
for r in $(seq 1 "$rounds"); do
    l=$(liggghts_rate)
    o1=$(ours 1)
    o2=$(ours 2)
    ours 1 > "$work/pair" &
    p2=$(ours 1)
    wait $!
    p1=$(cat "$work/pair")
    awk -v r="$r" -v l="$l" -v a="$o1" -v b="$o2" -v c="$p1" -v d="$p2" 'BEGIN { printf "| %d | %.2f | %.2f | %.2f× | %.2f | %.2f× | %.2f× |\n", r, l / 1e6, a / 1e6, a / l, b / 1e6, b / a, (c + d) / a }'
    awk -v l="$l" -v a="$o1" -v b="$o2" -v c="$p1" -v d="$p2" 'BEGIN { print a / l, b / a, (c + d) / a }' >> "$work/ratios"
done
echo
echo "median: $(cut -d' ' -f1 "$work/ratios" | median | xargs printf '%.2f')× LIGGGHTS on one thread (target 3×), $(cut -d' ' -f2 "$work/ratios" | median | xargs printf '%.2f')× from one thread to two (target 1.8×; the machine gives two independent runs $(cut -d' ' -f3 "$work/ratios" | median | xargs printf '%.2f')×)"
