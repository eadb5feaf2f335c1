"""Issue 4, item 6: a multi-superquadric dumbbell (two overlapping spheres, one rigid
body) tumbling onto a rigid wall, gravity off.

- No contact between its own elements: the pair list never holds a pair of one body and
  no pair contact is ever reported (the only partner would be itself).
- Angular momentum balance of the impact about the contact point P: with no other
  force, L_P = L_cm + m (x - P) x v is the same before and after. P is computed
  independently of the force kernel, from the pose of the touching element (its centre
  minus (r - delta/2) along the wall normal), averaged over the impact with the force
  magnitude as weight.
"""
import math

import numpy as np

from dem_scenes import DENSITY, make_sim
from rotor import matrix

R_E = 2e-3           # element radius
OFFSET = 1.5e-3      # element centres at +-OFFSET along the own x axis (they overlap)


def test_dumbbell_impact_on_wall():
    shape = {"kind": "multi-superquadric", "material": "grain", "elements": [
        {"semi_axes": [R_E] * 3, "blockiness": [2.0, 2.0], "offset": [-OFFSET, 0.0, 0.0]},
        {"semi_axes": [R_E] * 3, "blockiness": [2.0, 2.0], "offset": [OFFSET, 0.0, 0.0]}]}
    tilt = math.radians(35.0)  # own x axis dipped: the +x element is the lower one
    q0 = [math.cos(tilt / 2), 0.0, math.sin(tilt / 2), 0.0]
    z0 = OFFSET * math.sin(tilt) + R_E + 2e-5
    inter = [{"materials": ["grain", "wall"], "friction": 0.3, "restitution": 0.6,
              "damping_tangential": 0.3, "rolling_friction": 0.0}]
    dt = 2e-6
    sim = make_sim(dt, shapes={"bell": shape},
                   particles=[{"shape": "bell", "position": [0.0, 0.0, z0],
                               "orientation": q0, "velocity": [0.4, 0.1, -1.0],
                               "angular_velocity": [5.0, -40.0, 10.0]}],
                   walls=[{"point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0],
                           "material": "wall"}],
                   interactions=inter)
    b = sim.bodies
    mass = float(b.mass[0])
    centroid = np.array(sim.scene.shapes["bell"].shape.centroid)
    offsets = np.array([[-OFFSET, 0, 0], [OFFSET, 0, 0]]) - centroid

    def state():
        b.refresh_angular_velocity()
        return b.position[0].copy(), b.velocity[0].copy(), b.angular_momentum[0].copy()

    before = state()
    kinetic_before = b.kinetic_energy()
    weights, points = [], []
    touched = False
    for _ in range(20000):
        sim.step(1)
        assert sim.stats.contacts == 0
        assert not np.any(sim.pairs[:, 0] == sim.pairs[:, 2])
        if sim.stats.wall_contacts:
            touched = True
            rot = matrix(sim.own_orientations()[0])
            centres = b.position[0] + offsets @ rot.T
            k = int(np.argmin(centres[:, 2]))
            delta = R_E - centres[k, 2]
            assert delta > 0 and centres[1 - k, 2] > R_E  # one element touches
            points.append(centres[k] - np.array([0.0, 0.0, R_E - 0.5 * delta]))
            weights.append(np.linalg.norm(b.force[0]))
        elif touched:
            break
    assert touched and sim.stats.wall_contacts == 0
    after = state()
    kinetic_after = b.kinetic_energy()
    p = np.average(np.array(points), axis=0, weights=np.array(weights))

    def l_about(s):
        x, v, l_cm = s
        return l_cm + mass * np.cross(x - p, v)

    l0, l1 = l_about(before), l_about(after)
    impulse = mass * np.linalg.norm(after[1] - before[1])
    # the impact changes L_cm by O(impulse x lever); the balance about P holds to the
    # motion of the contact point during the impact (~ 1e-3 of that)
    change = np.linalg.norm(after[2] - before[2])
    assert change > 0.1 * impulse * R_E  # the impact does turn the body
    assert np.linalg.norm(l1 - l0) < 2e-3 * change
    assert kinetic_after < kinetic_before  # dissipative impact
    assert abs(mass / (DENSITY * sim.scene.shapes["bell"].shape.volume) - 1) < 1e-12
