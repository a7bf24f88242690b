#!/usr/bin/env bash
# End-to-end `kinefit ik` on long generated TRC trials (bench/long_trc.py): frames per
# second of CPU time (reading, tracking, writing; no report) and peak RSS from
# /usr/bin/time -v, per trial length. Not a test: figures go to bench/RESULTS.md.
# Usage: bench/stream_bench.sh [SECONDS ...]   (default: 600 3600; 86400 = 24 h, a 5.6 GB TRC)
# FORMAT=c3d: the long TRC converted to a C3D (`kinefit convert`, float, Intel) and that tracked.
# Pinned to CPU 0; each generated TRC and its outputs are deleted after its run.
set -euo pipefail
cd "$(dirname "$0")/.."
kinefit=${KINEFIT:-build/release/apps/kinefit/kinefit}  # KINEFIT=another build's binary (a base to compare with)
format=${FORMAT:-trc}
work=$(mktemp -d "${TMPDIR:-/tmp}/kinefit_stream_bench.XXXXXX")
trap 'rm -rf "$work"' EXIT
"$kinefit" synth --model lower-limb --sensors v1-markers --motion walk --rate 100 --noise-mm 1 -o "$work/walk" >/dev/null
"$kinefit" convert "$work/walk" "$work/walk.trc" >/dev/null
printf '| trial | frames | %s MB | CPU s | frames/s (CPU) | wall s | peak RSS MB |\n|---|---|---|---|---|---|---|\n' "${format^^}"
for seconds in "${@:-600 3600}"; do
  for s in $seconds; do
    python3 bench/long_trc.py "$work/walk.trc" "$s" "$work/long.trc"
    if [ "$format" = c3d ]; then build/release/apps/kinefit/kinefit convert "$work/long.trc" "$work/long.c3d" >/dev/null; rm "$work/long.trc"; fi
    taskset -c 0 /usr/bin/time -v "$kinefit" ik --model lower-limb --sensors v1-markers --data "$work/long.$format" \
      -o "$work/out" --no-report >/dev/null 2>"$work/time.txt"
    frames=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['frames'])" "$work/out/summary.json")
    user=$(awk -F': ' '/User time/ {print $2}' "$work/time.txt")
    sys=$(awk -F': ' '/System time/ {print $2}' "$work/time.txt")
    wall=$(awk -F': ' '/Elapsed/ {print $2}' "$work/time.txt")
    rss=$(awk -F': ' '/Maximum resident/ {print $2}' "$work/time.txt")
    mb=$(du -m "$work/long.$format" | cut -f1)
    python3 -c "import sys; s,f,mb,u,y,w,r=sys.argv[1:]; c=float(u)+float(y); print(f'| {float(s)/60:g} min | {f} | {mb} | {c:.2f} | {int(f)/c:,.0f} | {w} | {int(r)/1024:.0f} |')" \
      "$s" "$frames" "$mb" "$user" "$sys" "$wall" "$rss"
    rm -rf "$work/out" "$work/long.$format"
  done
done
