# Fly on the default noisy sensors (docs/control.md section 10) with the oracle detector
# (the true health, controller.detection_delay later): the noise alone, against
# residual_noisy.yaml's noise and detection.
sensors:
  enabled: true
