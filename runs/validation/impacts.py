"""Single impacts against theory at several dt: head-on Hertz (sphere-sphere and
sphere-wall, tolerance 1 %), restitution of damped impacts (1 %), oblique sliding impact
against the rigid-body limit of physics.md (2 %). The damped-oblique rows compare with
the formula as written (1 + e): they are reported, not enforced (see README).
Exit 1 when an enforced tolerance is missed."""
import math
import sys

import _path  # noqa: F401
from impacts import head_on, oblique_wall, sliding_impulses
from pardem.forces.normal import CLIP_NORMAL_FORCE, restitution_from_damping
from pardem.scene import normal_damping_from_restitution


def main() -> int:
    ok = True
    print("head-on elastic, speed 1 m/s: relative errors")
    print(f"{'target':7s} {'t_c/dt':>6s} {'delta_max':>10s} {'F_max':>10s} {'t_c':>10s}")
    for target in ("sphere", "wall"):
        for steps in (50, 100, 200):
            r = head_on(target, 1.0, steps)
            errs = [r["delta_max"] / r["delta_theory"] - 1, r["force_max"] / r["force_theory"] - 1,
                    r["contact_time"] / r["contact_time_theory"] - 1]
            ok &= max(map(abs, errs)) < 0.01
            print(f"{target:7s} {steps:6d} " + " ".join(f"{e:10.2e}" for e in errs))
    print("\nrestitution (wall), relative error vs restitution_from_damping(C_n, clipped)")
    print(f"{'e':>5s} {'C_n':>7s} " + " ".join(f"{'t_c/' + str(s):>9s}" for s in (50, 100, 200, 400)))
    for e in (0.1, 0.3, 0.5, 0.7, 0.9, 1.0):
        c_n = normal_damping_from_restitution(e)
        target = restitution_from_damping(c_n, clipped=CLIP_NORMAL_FORCE) if c_n > 0 else 1.0
        errs = [head_on("wall", 1.0, s, restitution=e)["restitution"] / target - 1
                for s in (50, 100, 200, 400)]
        ok &= abs(errs[-1]) < 0.01
        print(f"{e:5.2f} {c_n:7.4f} " + " ".join(f"{x:9.2e}" for x in errs))
    print("\noblique sphere-wall, sliding regime (t_c/100): errors vs 1 - mu(1+e)/tan(theta), "
          "2.5 mu (1+e) v cos(theta)/R")
    print(f"{'theta':>5s} {'mu':>4s} {'e':>5s} {'margin':>6s} {'v_t ratio':>10s} {'spin':>10s} "
          f"{'v_t (impl.)':>11s} {'spin (impl.)':>12s}")
    for theta, mu, e in ((70.0, 0.3, 1.0), (60.0, 0.1, 1.0), (80.0, 0.3, 1.0),
                         (72.0, 0.2, 0.5), (72.0, 0.2, 0.8)):
        law = {} if e == 1.0 else {"restitution": e}
        r = oblique_wall(theta, mu, **law)
        err_t = r["tangential_restitution"] / r["tangential_theory"] - 1
        err_w = r["spin"] / r["spin_theory"] - 1
        if e == 1.0:
            ok &= abs(err_t) < 0.02 and abs(err_w) < 0.02
            impl_t = impl_w = float("nan")
        else:
            _, friction = sliding_impulses(normal_damping_from_restitution(e))
            v_t = 1 - mu * friction / math.tan(math.radians(theta))
            impl_t = r["tangential_restitution"] / v_t - 1
            impl_w = r["spin"] / (r["spin_theory"] * friction / (1 + r["restitution"])) - 1
            ok &= abs(impl_t) < 0.02 and abs(impl_w) < 0.02
        print(f"{theta:5.0f} {mu:4.1f} {r['restitution']:5.3f} {r['sliding_margin']:6.2f} "
              f"{err_t:10.2e} {err_w:10.2e} {impl_t:11.2e} {impl_w:12.2e}")
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
