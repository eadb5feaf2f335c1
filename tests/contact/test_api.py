"""pardem.contacts(...): shapes, centre-of-mass convention, composed bodies, symmetry."""
from __future__ import annotations

import numpy as np
import pytest

from pardem.contact import Contact, contacts
from pardem.shapes import Element, MultiSuperquadric, PolySuperquadric, Superquadric
import narrow_reference as ref

IDENTITY = (1.0, 0.0, 0.0, 0.0)


def test_two_spheres():
    a, b = Superquadric(0.5, 0.5, 0.5, 2, 2), Superquadric(0.3, 0.3, 0.3, 2, 2)
    (c,) = contacts(a, [0, 0, 0], IDENTITY, b, [0.0, 0.7, 0.0], IDENTITY)
    assert isinstance(c, Contact)
    assert c.overlap == pytest.approx(0.1, abs=1e-14)
    np.testing.assert_allclose(c.normal, [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(c.point, [0, 0.45, 0], atol=1e-14)
    assert (c.element_i, c.element_j, c.status) == (0, 0, 0)
    assert contacts(a, [0, 0, 0], IDENTITY, b, [0.0, 0.81, 0.0], IDENTITY) == []


def test_poly_superquadric_position_is_its_centre_of_mass():
    poly = PolySuperquadric(plus=(1.0, 0.6, 0.5), minus=(0.5, 0.6, 0.5), n1=4.0, n2=4.0)
    sphere = Superquadric(0.2, 0.2, 0.2, 2, 2)
    cx = poly.centroid[0]
    assert cx > 0.0
    # the +x face is at 1.0 - cx from the centre of mass; rotate the pair by 90 deg about z
    q = (np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4))
    d = 1.0 - cx + 0.2 - 0.01
    (c,) = contacts(poly, [1.0, 2.0, 3.0], q, sphere, [1.0, 2.0 + d, 3.0], IDENTITY)
    assert c.overlap == pytest.approx(0.01, rel=1e-9)
    np.testing.assert_allclose(c.normal, [0, 1, 0], atol=1e-10)


def test_multi_superquadric_gives_every_touching_element_pair():
    ball = Superquadric(0.25, 0.25, 0.25, 2, 2)
    dumbbell = MultiSuperquadric([Element(ball, offset=(-0.6, 0, 0)), Element(ball, offset=(0.6, 0, 0))])
    # a flat plate: at |x| = 0.6 its top lies 0.2 (1 - 0.15^10)^(1/10) = 0.2 - 1e-10 high
    plate = Superquadric(4.0, 1.0, 0.2, 10.0, 10.0)
    # the dumbbell lies on the plate, both balls sinking 0.01 into it
    found = contacts(plate, [0, 0, 0], IDENTITY, dumbbell, [0, 0, 0.44], IDENTITY)
    assert sorted(c.element_j for c in found) == [0, 1]
    for c in found:
        assert c.element_i == 0
        assert c.overlap == pytest.approx(0.01, rel=1e-7)
        np.testing.assert_allclose(c.normal, [0, 0, 1], atol=1e-8)
    # tilt by 0.04 rad about +y: the ball at +x sinks 0.024 deeper, the one at -x lifts off
    q = (np.cos(0.02), 0.0, np.sin(0.02), 0.0)
    (c,) = contacts(plate, [0, 0, 0], IDENTITY, dumbbell, [0, 0, 0.44], q)
    assert c.element_j == 1
    assert c.overlap == pytest.approx(0.01 + 0.6 * np.sin(0.04), rel=1e-6)


def test_contacts_mirror_under_exchange_and_match_reference():
    rng = np.random.default_rng(21)
    a = Superquadric(0.6, 0.4, 0.3, 5.0, 3.0)
    b = PolySuperquadric(plus=(0.5, 0.3, 0.4), minus=(0.35, 0.3, 0.25), n1=3.5, n2=2.5)
    hits = 0
    for _ in range(8):
        qa, qb = ref.random_quaternion(rng), ref.random_quaternion(rng)
        pb = rng.normal(size=3)
        pb *= 0.6 / np.linalg.norm(pb)
        ij = contacts(a, [0, 0, 0], qa, b, pb, qb)
        ji = contacts(b, pb, qb, a, [0, 0, 0], qa)
        assert len(ij) == len(ji)
        for c, m in zip(ij, ji):
            hits += 1
            assert m.overlap == pytest.approx(c.overlap, rel=1e-8)
            np.testing.assert_allclose(m.normal, -c.normal, atol=1e-8)
            np.testing.assert_allclose(m.point, c.point, atol=1e-8)
            # independent solve; element origins are centre of mass + R (0 - centroid)
            e_a = ref.Element(a.params(), -ref.rotation(qa) @ a.centroid, qa)
            e_b = ref.Element(b.params(), pb - ref.rotation(qb) @ b.centroid, qb)
            overlap, normal, point, _ = ref.contact(e_a, e_b)
            assert c.overlap == pytest.approx(overlap, rel=1e-6)
            np.testing.assert_allclose(c.normal, normal, atol=1e-7)
    assert hits >= 3
