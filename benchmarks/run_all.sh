#!/usr/bin/env bash
# The whole benchmark suite in one command (issue 8): every script of benchmarks/README.md
# one after the other, each one's output in its own log.
#
#   bash benchmarks/run_all.sh [--quick] [LOG_DIR]
#
# --quick shortens the long runs (fewer pairs, steps and repeats; the figures are then
# rougher than the README's). The full suite takes about an hour on a 2-core machine,
# --quick about 30 minutes (settling the 20k bed takes 15 of them the first time);
# check_front_end.py adds about 12 minutes (about 2 with --quick). The settled-bed checkpoints are made on first use in /tmp
# (benchmarks/settled.py). The LIGGGHTS side by side runs when `liggghts` is installed
# (apt-get install liggghts). Exits non-zero when a benchmark fails, after running the rest.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
quick=0
if [[ "${1:-}" == "--quick" ]]; then quick=1; shift; fi
logs="${1:-$root/benchmarks/logs-$(date +%Y%m%d-%H%M%S)}"
mkdir -p "$logs"
py="$root/.venv/bin/python"
mpi2=("$root/scripts/mpirun" -n 2 "$py")
pour="$root/runs/bench/pour_superquadric.toml"
bed20k="$root/runs/bench/bed20k_superquadric.toml"
if (( quick )); then
    narrow=(--pairs 1000 --repeat 3 --reference 10); stress=(--pairs 20000 --hard 500 --reference 20)
    steps=(--steps 10000); beds=(--steps 20000 --window 2000); scaling=(--steps 300)
    startup=(--repeats 1); precision=(--time 0.002 --repeat 1); ligg=10000
    rebuild=(--repeat 50); front_end=(../src/pardem/data/default.toml ../runs/bench/pour_sphere.toml)
else
    narrow=(); stress=(); steps=(--steps 20000); beds=(); scaling=(--steps 1000)
    startup=(); precision=(); ligg=100000; rebuild=(); front_end=()
fi
failed=()

run() {  # run NAME COMMAND...: the command's output to LOG_DIR/NAME.log, timed
    local name="$1"; shift
    echo "[$(date +%H:%M:%S)] $name"
    local started=$SECONDS
    if (cd "$here" && "$@") > "$logs/$name.log" 2>&1; then
        echo "    done in $((SECONDS - started)) s"
    else
        echo "    FAILED after $((SECONDS - started)) s (see $logs/$name.log)"
        failed+=("$name")
    fi
}

run startup "$py" bench_startup.py "${startup[@]}"
run front-end "$py" check_front_end.py "${front_end[@]}"
run kernels "$py" bench_kernels.py
run narrow "$py" bench_narrow.py "${narrow[@]}"
run stress "$py" stress_narrow.py "${stress[@]}"
run broad "$py" bench_broad.py
run timestep "$py" bench_timestep.py
run oblique "$py" bench_oblique.py
run settled "$py" bench_settled.py "$pour"
run settled-phases "$py" bench_settled.py "$pour" --phases
run specialise "$py" bench_specialise.py "$pour"
run precision "$py" bench_precision.py "$pour" "${precision[@]}"
run beds "$py" bench_beds.py "${beds[@]}"
run memory "$py" bench_memory.py "$pour"
run pour "$py" bench_pour.py superquadric "${steps[@]}"
run scaling-1 "$py" bench_scaling.py "$pour" "${scaling[@]}"
run scaling-2 "${mpi2[@]}" bench_scaling.py "$pour" "${scaling[@]}"
# 2 ranks first: that call settles the 20k bed (15 min on 2 ranks; the 1-rank call reuses it)
run scaling20k-2 "${mpi2[@]}" bench_scaling.py "$bed20k" --settle 40000 "${scaling[@]}"
run scaling20k-1 "$py" bench_scaling.py "$bed20k" --settle 40000 "${scaling[@]}"
run rebuild-1 "$py" bench_rebuild.py "$root/runs/bench/pour_sphere.toml" "${rebuild[@]}"
run rebuild-2 "${mpi2[@]}" bench_rebuild.py "$root/runs/bench/pour_sphere.toml" "${rebuild[@]}"
run balance "${mpi2[@]}" bench_balance.py "$pour" "${steps[@]}"
run proxy "${mpi2[@]}" bench_proxy.py "$pour" "${steps[@]}"
run output-1 "$py" bench_output.py
run output-2 "${mpi2[@]}" bench_output.py
if command -v liggghts > /dev/null; then
    run liggghts bash liggghts_side_by_side.sh "$ligg"
else
    echo "liggghts not installed: side by side skipped (apt-get install liggghts)"
fi
echo "logs in $logs"
if (( ${#failed[@]} )); then
    echo "failed: ${failed[*]}"
    exit 1
fi
