"""The rigid bodies of a run as a structure of arrays (design.md "Data").

Rows 0..n_owned-1 are owned by this rank, any rows after them are ghosts. Orientation is
stored as the PRINCIPAL quaternion q_p (principal frame -> world) with the world angular
momentum, the state the NO_SQUISH integrator advances (dynamics.integrator); the shape's
own-frame quaternion of interface.md is q = q_p conj(q_a), q_a the shape's principal
rotation (ShapeTable.shape_principal_quat), converted only at input and output.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pardem.dynamics.integrator import angular_momenta, angular_velocities
from pardem.dynamics.rotation import quat_multiply, quat_multiply_conjugate
from pardem.shapes.table import ShapeTable


@dataclass
class Bodies:
    """Per-body arrays, float64 / int64, C-contiguous (Numba compiles each kernel once)."""

    id: np.ndarray                # (N,) int64 global id
    shape: np.ndarray             # (N,) int64 index into the shape table
    material: np.ndarray          # (N,) int64 index into the run's material list
    position: np.ndarray          # (N, 3) centre of mass, world
    velocity: np.ndarray          # (N, 3)
    quaternion: np.ndarray        # (N, 4) principal frame -> world
    angular_momentum: np.ndarray  # (N, 3) world, about the centre of mass
    mass: np.ndarray              # (N,)
    inv_mass: np.ndarray          # (N,)
    inv_inertia: np.ndarray       # (N, 3) 1 / principal moments
    force: np.ndarray = field(init=False)
    torque: np.ndarray = field(init=False)
    angular_velocity: np.ndarray = field(init=False)  # world, derived from L each step

    def __post_init__(self) -> None:
        n = len(self.id)
        self.force = np.zeros((n, 3))
        self.torque = np.zeros((n, 3))
        self.angular_velocity = np.zeros((n, 3))
        self.refresh_angular_velocity()

    def __len__(self) -> int:
        return len(self.id)

    def refresh_angular_velocity(self) -> None:
        angular_velocities(self.quaternion, self.angular_momentum, self.inv_inertia,
                           self.angular_velocity)

    def own_quaternions(self, table: ShapeTable) -> np.ndarray:
        """Own-frame orientations (interface.md convention), (N, 4)."""
        out = np.empty_like(self.quaternion)
        q_a = table.shape_principal_quat[self.shape]
        for row in range(len(self)):  # output only, not on the step path
            quat_multiply_conjugate(self.quaternion[row], q_a[row], out[row])
        return out

    def kinetic_energy(self) -> float:
        translational = 0.5 * np.sum(self.mass * np.einsum("ij,ij->i", self.velocity,
                                                            self.velocity))
        rotational = 0.5 * np.sum(np.einsum("ij,ij->i", self.angular_velocity,
                                            self.angular_momentum))
        return float(translational + rotational)


def make_bodies(table: ShapeTable, shape: np.ndarray, density: np.ndarray,
                material: np.ndarray, position: np.ndarray, own_quaternion: np.ndarray,
                velocity: np.ndarray, angular_velocity: np.ndarray,
                ids: np.ndarray | None = None) -> Bodies:
    """Bodies from interface.md quantities: own-frame orientation, world angular velocity.

    density is per body [kg/m^3]; masses and inertias follow from the shape table.
    """
    shape = np.ascontiguousarray(shape, dtype=np.int64)
    n = len(shape)
    mass = table.shape_volume[shape] * density
    moments = table.shape_principal_moments[shape] * density[:, None]
    principal = np.empty((n, 4))
    q_a = table.shape_principal_quat[shape]
    own = np.ascontiguousarray(own_quaternion, dtype=np.float64)
    for row in range(n):  # set-up only
        quat_multiply(own[row], q_a[row], principal[row])
    inv_inertia = 1.0 / moments
    momentum = np.zeros((n, 3))
    angular_momenta(principal, np.ascontiguousarray(angular_velocity, dtype=np.float64),
                    inv_inertia, momentum)
    return Bodies(
        id=np.arange(n, dtype=np.int64) if ids is None else np.asarray(ids, dtype=np.int64),
        shape=shape,
        material=np.ascontiguousarray(material, dtype=np.int64),
        position=np.ascontiguousarray(position, dtype=np.float64).copy(),
        velocity=np.ascontiguousarray(velocity, dtype=np.float64).copy(),
        quaternion=principal,
        angular_momentum=momentum,
        mass=mass,
        inv_mass=1.0 / mass,
        inv_inertia=inv_inertia,
    )
