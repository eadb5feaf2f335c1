#!/usr/bin/env bash
# rank_invariance.sh [OUT_DIR] [STEPS]: the 10^4-step rank-invariance run on 1, 2 and 3 ranks (3 oversubscribed on 2 cores),
# then the comparison; exits 1 when the positions differ by more than 1e-9 d_eq.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/../.."
out="${1:-$(mktemp -d)}"
mkdir -p "$out"
steps="${2:-10000}"
for ranks in 1 2 3; do
    "$root/scripts/mpirun" -n "$ranks" "$root/.venv/bin/python" "$here/rank_invariance.py" \
        --steps "$steps" --out "$out/state-$ranks.npz"
done
"$root/.venv/bin/python" "$here/rank_invariance.py" --compare "$out"/state-{1,2,3}.npz
