# Fly on the default noisy sensors (docs/control.md section 10) and decide failures from
# the measured gyro, accelerometer and rotor-speed telemetry (section 11), not the oracle.
#   rotorloss simulate --failed 2 --failure-time 1 --config examples/configs/residual_noisy.yaml
sensors:
  enabled: true
controller:
  detector: residual
