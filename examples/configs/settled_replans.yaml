# Issue 21, session 17: a held vehicle replans from the converged hover (library flights apply)
# rather than after 3 s from wherever it is: it waits up to 12 s for the hover to settle.
# In cases 148 and 159 of the mover study, 11 replans from an unconverged root all ended at the
# 10-flight budget with no path (docs/planning.md, "Session 17").
planner:
  replan_unsettled_after: 12.0
