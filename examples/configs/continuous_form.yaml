# The continuous-time flight controller (no sampling: the chain is
# evaluated at every integrator stage) with the integrator the paper
# reproductions were measured with: Drake's error-controlled RK3 at 1e-4.
# Equal to rotorloss_drake.config.continuous_form() (tests/unit/test_config.py).
controller:
  rate_hz: 0.0
simulation:
  simulator:
    integration_scheme: runge_kutta3
    max_step_size: 0.1
    accuracy: 1.0e-4
    use_error_control: true
