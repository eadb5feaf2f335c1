"""Free asymmetric rotor (ellipsoid 3 x 2 x 1 mm, spun near its intermediate axis) through
the Simulation for 10^5 steps, against Euler's equations + the quaternion ODE (scipy).
Tolerances: energy and |L| drift <= 1e-6, flip count equal, omega error <= 1e-3 of
|omega|. (runs/validation/free_rotor.py checks the bare integrator.) Exit 1 on a miss."""
import sys

import _path  # noqa: F401
from rotor import compare


def main() -> int:
    r = compare(100_000, 1.5e-4, 50)
    checks = [("energy drift", r["energy_drift"], 1e-6),
              ("world L drift", r["momentum_drift"], 1e-6),
              ("L from own_orientations/angular_velocity", r["momentum_from_own"], 1e-6),
              ("flip time error / run length", r["flip_time_error"], 1e-4),
              ("omega error / |omega|", r["omega_error"], 1e-3),
              ("orientation error [rad]", r["orientation_error"], 1e-3)]
    ok = r["flips"] == r["flips_reference"] and r["flips"] >= 4
    print(f"intermediate-axis flips: {r['flips']} (Euler reference {r['flips_reference']})")
    for name, value, tol in checks:
        ok &= value <= tol
        print(f"{name:42s} {value:10.3e}  tol {tol:.0e}  {'ok' if value <= tol else 'MISS'}")
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
