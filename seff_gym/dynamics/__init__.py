"""Equations of motion and the plant's models, free of Gymnasium.

* :mod:`~seff_gym.dynamics.earth`: Earth's constants (their one home);
* :mod:`~seff_gym.dynamics.attitude`: quaternion kinematics, rigid-body dynamics and the
  RK4 integrator (the paper's conventions);
* :mod:`~seff_gym.dynamics.flight`: the flight tier's equations of motion (rigid body,
  wheels, external torques);
* :mod:`~seff_gym.dynamics.wheels`, :mod:`~seff_gym.dynamics.orbit`,
  :mod:`~seff_gym.dynamics.atmosphere`, :mod:`~seff_gym.dynamics.disturbances`,
  :mod:`~seff_gym.dynamics.sensors`, :mod:`~seff_gym.dynamics.randomization`: the flight
  tier's components;
* :mod:`~seff_gym.dynamics.relative_orbit`: relative motion under differential drag;
* :mod:`~seff_gym.dynamics.finite_difference`: the paper's finite-difference route to G and
  G' through the quaternion (Sections 3.1-3.2).
"""
