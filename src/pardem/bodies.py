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


# The per-body arrays that travel with a body between ranks (migration, ghosts).
STATE_ARRAYS = ("id", "shape", "material", "position", "velocity", "quaternion",
                "angular_momentum", "mass", "inv_mass", "inv_inertia", "force", "torque",
                "predicted_velocity", "predicted_angular_velocity", "position_at_build")


@dataclass
class Bodies:
    """Per-body arrays, float64 / int64, C-contiguous (Numba compiles each kernel once).

    Rows [0, n_owned) are this rank's bodies, the rest ghosts (copies of bodies owned by
    other ranks, refreshed every step)."""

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
    force: np.ndarray = None      # (N, 3) of the latest force evaluation
    torque: np.ndarray = None     # (N, 3)
    predicted_velocity: np.ndarray = None          # (N, 3) v(t + dt), for the contact laws
    predicted_angular_velocity: np.ndarray = None  # (N, 3) world
    # (N, 3) position at the latest neighbour-list build: a restart rebuilds from it
    position_at_build: np.ndarray = None
    n_owned: int = -1
    angular_velocity: np.ndarray = field(init=False)  # world, derived from L

    def __post_init__(self) -> None:
        n = len(self.id)
        for name in ("force", "torque", "predicted_velocity", "predicted_angular_velocity",
                     "position_at_build"):
            if getattr(self, name) is None:
                setattr(self, name, np.zeros((n, 3)))
        if self.n_owned < 0:
            self.n_owned = n
        self.angular_velocity = np.zeros((n, 3))
        self.refresh_angular_velocity()

    def __len__(self) -> int:
        return len(self.id)

    def arrays(self, owned_only: bool = False) -> dict[str, np.ndarray]:
        rows = slice(0, self.n_owned) if owned_only else slice(None)
        return {name: getattr(self, name)[rows] for name in STATE_ARRAYS}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], n_owned: int) -> Bodies:
        return cls(**{name: np.ascontiguousarray(arrays[name]) for name in STATE_ARRAYS},
                   n_owned=n_owned)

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
        """Kinetic energy of the owned rows [J]."""
        owned = slice(0, self.n_owned)
        translational = 0.5 * np.sum(self.mass[owned] * np.einsum(
            "ij,ij->i", self.velocity[owned], self.velocity[owned]))
        rotational = 0.5 * np.sum(np.einsum("ij,ij->i", self.angular_velocity[owned],
                                            self.angular_momentum[owned]))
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
