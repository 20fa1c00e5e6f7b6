# The sampled controller as one Drake system (issue 23; docs/control.md
# section 8, "Session 29" and "Session 30"): the position controller, the
# detected case's attitude controller and mixer, the switch and, with the
# oracle detector, its decision rule, in one periodic update that calls the
# same law functions. The same flights as the default bit for bit, with
# fewer Python crossings per sample; no numba needed.
simulation:
  fused_controller: true
