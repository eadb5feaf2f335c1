#!/usr/bin/env bash
# Side by side with LIGGGHTS 3.8: the seed's bed, 1500 grains of equal-volume diameter
# 5 mm, Table 1 material, 60 mm box, dt = 1e-5 s, Hertz with tangential history, STEPS
# steps (default 100,000), on 1 and 2 ranks, one run after the other on this machine.
# Prints the wall time of each and the throughput ratio pardem / LIGGGHTS.
#
#   bash benchmarks/liggghts_side_by_side.sh [STEPS] [sphere|superquadric] [REPEATS]
#
# REPEATS (default 1) rounds of LIGGGHTS then pardem on 1 then 2 ranks, alternating, so
# the machine's drift falls on both codes alike; with more than one the script ends
# with the medians of each code's times and of the ratios of the same round.
#
# sphere (the default): Debian's `liggghts` (apt-get install liggghts) runs
# ../shared/bench/in.pack_sphere; pardem runs runs/bench/pour_sphere.toml.
# superquadric: Debian's build has no superquadric atom style, so LIGGGHTS comes from a
# source build (benchmarks/build_liggghts_superquadric.sh), named by PARDEM_LIGGGHTS
# (default /opt/liggghts-sq/bin/lmp_sq); it runs ../shared/bench/in.pack_superquadric and
# pardem runs runs/bench/pour_superquadric.toml (a = b, c = 1.5 a, n1 = n2 = 4).
# Both decks are used unchanged; pardem's scene has the same N, dt, material, box and
# step count.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
steps=${1:-100000}
bed=${2:-sphere}
repeats=${3:-1}
[[ "$repeats" =~ ^[1-9][0-9]*$ ]] || { echo "liggghts_side_by_side.sh: REPEATS must be a positive integer, got '$repeats'" >&2; exit 2; }
case "$bed" in
  sphere) liggghts=${PARDEM_LIGGGHTS:-liggghts}
          hint="needs Debian's liggghts: apt-get install liggghts" ;;
  superquadric) liggghts=${PARDEM_LIGGGHTS:-/opt/liggghts-sq/bin/lmp_sq}
          hint="needs LIGGGHTS built with superquadrics: bash benchmarks/build_liggghts_superquadric.sh" ;;
  *) echo "liggghts_side_by_side.sh: bed must be sphere or superquadric, got '$bed'" >&2; exit 2 ;;
esac
deck=${PARDEM_LIGGGHTS_DECK:-$here/../shared/bench/in.pack_$bed}
command -v "$liggghts" >/dev/null || { echo "$liggghts: not found; $hint" >&2; exit 2; }
[ -f "$deck" ] || { echo "$deck: file not found" >&2; exit 2; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s/^steps = 100000/steps = $steps/" "$here/runs/bench/pour_$bed.toml" > "$work/pour.toml"
"$here/.venv/bin/python" -m pardem check --compile "$work/pour.toml" > /dev/null

seconds() { local start end; start=$(date +%s.%N); "$@" > "$work/last.log" 2>&1; end=$(date +%s.%N)
  python3 -c "print($end - $start)"; }

echo "bed: $bed, $steps steps, $repeats round(s); LIGGGHTS: $liggghts"
printf '%-6s %-6s %14s %14s %10s\n' round ranks "LIGGGHTS [s]" "pardem [s]" "ratio"
for round in $(seq 1 "$repeats"); do
  for ranks in 1 2; do
    (cd "$work" && t_l=$(seconds "$here/scripts/mpirun" -n "$ranks" "$liggghts" -in "$deck" \
        -var px "$ranks" -var nrun "$steps" -var dfreq 1000000 -var ofreq 1000000) && echo "$t_l" > "$work/l$ranks")
    grep -q "Loop time" "$work/last.log" || { cat "$work/last.log" >&2; exit 1; }
    (cd "$work" && t_p=$(seconds "$here/scripts/mpirun" -n "$ranks" "$here/.venv/bin/python" -m pardem -q \
        run "$work/pour.toml" --out "$work/p$ranks.h5") && echo "$t_p" > "$work/p$ranks")
    l=$(cat "$work/l$ranks"); p=$(cat "$work/p$ranks")
    echo "$ranks $l $p" >> "$work/rounds"
    printf '%-6s %-6s %14.1f %14.1f %10.3f\n' "$round" "$ranks" "$l" "$p" "$(python3 -c "print($l / $p)")"
  done
done
if (( repeats > 1 )); then
  python3 - "$work/rounds" <<'SUMMARY'
import statistics, sys
rows = [line.split() for line in open(sys.argv[1])]
for ranks in ("1", "2"):
    mine = [(float(l), float(p)) for r, l, p in rows if r == ranks]
    print(f"median {ranks} rank(s): LIGGGHTS {statistics.median(l for l, _ in mine):.1f} s, "
          f"pardem {statistics.median(p for _, p in mine):.1f} s, ratio of each round "
          f"{statistics.median(l / p for l, p in mine):.3f}")
SUMMARY
fi
