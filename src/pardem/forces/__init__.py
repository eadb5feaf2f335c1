"""Contact force laws (seed Eqs. 14-18) and the per-contact pair kernels."""
from pardem.forces.effective import (effective_mass, effective_modulus, effective_radius,
                                     effective_shear_modulus, slip_ratio)
from pardem.forces.normal import (damping_from_restitution, hertz_contact_time,
                                  hertz_damping_coefficient, hertz_elastic_force,
                                  hertz_max_overlap, normal_force, restitution_from_damping)
from pardem.forces.pair import (effective_parameters, interaction_parameters,
                                pair_force_friction, pair_force_full, pair_force_normal,
                                pair_force_rolling)
from pardem.forces.rolling import rolling_torque
from pardem.forces.tangential import (advanced_history, max_tangential_displacement,
                                      projected_history, tangential_force)

__all__ = ["advanced_history", "damping_from_restitution", "effective_mass",
           "effective_modulus", "effective_parameters", "effective_radius",
           "effective_shear_modulus", "hertz_contact_time", "hertz_damping_coefficient",
           "hertz_elastic_force", "hertz_max_overlap", "interaction_parameters",
           "max_tangential_displacement", "normal_force", "pair_force_friction",
           "pair_force_full", "pair_force_normal", "pair_force_rolling",
           "projected_history", "restitution_from_damping", "rolling_torque",
           "slip_ratio", "tangential_force"]
