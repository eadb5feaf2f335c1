#!/usr/bin/env bash
# Side by side with LIGGGHTS 3.8 (Debian's `liggghts`): the seed's sphere bed, 1500
# spheres d = 5 mm, Table 1 material, 60 mm box, dt = 1e-5 s, Hertz with tangential
# history, STEPS steps (default 100,000), on 1 and 2 ranks, one run after the other on
# this machine. Prints the wall time of each and the throughput ratio pardem / LIGGGHTS.
#
#   bash benchmarks/liggghts_side_by_side.sh [STEPS]
#
# The LIGGGHTS deck is ../shared/bench/in.pack_sphere (unchanged); pardem runs
# runs/bench/pour_sphere.toml with the same N, dt, material, box and step count.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
steps=${1:-100000}
deck=${PARDEM_LIGGGHTS_DECK:-$here/../shared/bench/in.pack_sphere}
command -v liggghts >/dev/null || { echo "needs Debian's liggghts: apt-get install liggghts" >&2; exit 2; }
[ -f "$deck" ] || { echo "$deck: file not found" >&2; exit 2; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s/^steps = 100000/steps = $steps/" "$here/runs/bench/pour_sphere.toml" > "$work/pour_sphere.toml"
"$here/.venv/bin/python" -m pardem check --compile "$work/pour_sphere.toml" > /dev/null

seconds() { local start end; start=$(date +%s.%N); "$@" > "$work/last.log" 2>&1; end=$(date +%s.%N)
  python3 -c "print($end - $start)"; }

printf '%-6s %14s %14s %10s\n' ranks "LIGGGHTS [s]" "pardem [s]" "ratio"
for ranks in 1 2; do
  (cd "$work" && t_l=$(seconds "$here/scripts/mpirun" -n "$ranks" liggghts -in "$deck" \
      -var px "$ranks" -var nrun "$steps" -var dfreq 1000000 -var ofreq 1000000) && echo "$t_l" > "$work/l$ranks")
  grep -q "Loop time" "$work/last.log" || { cat "$work/last.log" >&2; exit 1; }
  (cd "$work" && t_p=$(seconds "$here/scripts/mpirun" -n "$ranks" "$here/.venv/bin/python" -m pardem -q \
      run "$work/pour_sphere.toml" --out "$work/p$ranks.h5") && echo "$t_p" > "$work/p$ranks")
  l=$(cat "$work/l$ranks"); p=$(cat "$work/p$ranks")
  printf '%-6s %14.1f %14.1f %10.3f\n' "$ranks" "$l" "$p" "$(python3 -c "print($l / $p)")"
done
