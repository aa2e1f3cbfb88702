"""Models of TULip's hardware, as the simulator runs them, and the tools that fit them to the thesis.

- :mod:`~tulip_qp.hardware.actuators`: ideal torque sources and the series-elastic actuators (section 2-2-2);
- :mod:`~tulip_qp.hardware.sensing`: what the controllers see: encoders, filtered velocity, CoM drift
  (sections 2-3, 10-2);
- :mod:`~tulip_qp.hardware.rod`: the disturbance rod of chapter 8 (eqs. 8-1 to 8-6);
- :mod:`~tulip_qp.hardware.fitting`: the measurements that fit the models' parameters to the thesis's
  figures (actuator bandwidth and rise time, the rod's cable length), for examples/ and tests.
"""
