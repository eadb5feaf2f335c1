"""Time integration of rigid bodies: velocity Verlet translation, NO_SQUISH rotation."""
from pardem.dynamics.integrator import (angular_momenta, angular_velocities,
                                        angular_velocity_from_momentum, drift_rotate,
                                        kick, momentum_from_angular_velocity,
                                        own_quaternion, principal_quaternion,
                                        rotate_free, rotational_energy)

__all__ = ["angular_momenta", "angular_velocities", "angular_velocity_from_momentum",
           "drift_rotate", "kick", "momentum_from_angular_velocity", "own_quaternion",
           "principal_quaternion", "rotate_free", "rotational_energy"]
