# The fastest flights this code flies (issue 23; docs/control.md section 8,
# "Session 29"): the sampled controller as one Drake system, its sample and
# the plant's derivative compiled by numba from the one source. The same
# flights as the default to round-off (1e-12 m); numba compiles each flight
# phase once per source (some seconds each, kept in the persistent cache).
simulation:
  fused_controller: true
  compiled_controller: true
  compiled_plant: true
