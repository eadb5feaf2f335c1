"""Closed elastic gas (27 spheres, Table 1 material, no friction / damping / gravity) in
a box of rigid or elastic walls: mechanical energy over 10^4 collisions at dt = t_c/50.
Tolerance: |E/E0 - 1| <= 1e-3 at every step and no gain beyond 1e-3. Exit 1 on a miss."""
import sys
import time

import _path  # noqa: F401
from energy_box import box_gas, run_gas

COLLISIONS = 10_000


def main() -> int:
    ok = True
    print(f"{'walls':8s} {'collisions':>10s} {'steps':>8s} {'max|dE/E0|':>11s} {'max gain':>10s} {'wall s':>7s}")
    for rigid in (True, False):
        started = time.perf_counter()
        sim = box_gas(rigid_walls=rigid)
        count, steps, worst, gain = run_gas(sim, COLLISIONS)
        ok &= count >= COLLISIONS and worst <= 1e-3 and gain <= 1e-3
        print(f"{'rigid' if rigid else 'elastic':8s} {count:10d} {steps:8d} {worst:11.3e} {gain:10.3e} "
              f"{time.perf_counter() - started:7.1f}")
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
