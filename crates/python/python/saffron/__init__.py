"""Saffron from Python: floating-base robot dynamics, whole-body RCF control and rapier
contact simulation, with NumPy arrays in and out.

    import saffron
    m = saffron.Model.from_urdf("models/biped.urdf", root="free-flyer")
    d = m.data()
    q = m.random_configuration(0)
    M = saffron.crba(m, d, q)

See the package stubs (``__init__.pyi``) for every function and its contract.
"""

from ._saffron import (
    Data,
    Frame,
    Joint,
    Model,
    Simulator,
    TrialController,
    WholeBodyController,
    __version__,
    aba,
    center_of_mass,
    centroidal_momentum_matrix,
    com_jacobian,
    crba,
    frame_jacobian,
    frame_placement,
    gravity_torques,
    kinetic_energy,
    nonlinear_effects,
    rnea,
    robustness_trial,
    run_scenario,
    stand_on_ground,
    trial_initial_state,
)

__all__ = [
    "Data",
    "Frame",
    "Joint",
    "Model",
    "Simulator",
    "TrialController",
    "WholeBodyController",
    "__version__",
    "aba",
    "center_of_mass",
    "centroidal_momentum_matrix",
    "com_jacobian",
    "crba",
    "frame_jacobian",
    "frame_placement",
    "gravity_torques",
    "kinetic_energy",
    "nonlinear_effects",
    "rnea",
    "robustness_trial",
    "run_scenario",
    "stand_on_ground",
    "trial_initial_state",
]
