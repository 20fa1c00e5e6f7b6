# Issue 21, session 25: a mission flies up to planner.flown_budget candidate
# flights ahead (holds, evasions, resumes, the transition's hold point);
# after that the straight-move model alone decides - the model the flown
# checks replaced.  Case 148 of the mover study (rotor 1) used the default
# 150 by 157 s and struck a mover at 265 s with no flown choice after.  This
# raises the budget so that every decision stays flown (docs/planning.md,
# "Session 25: the flown-candidate budget").
planner:
  flown_budget: 1000
# The FLY library flown one by one, as the rows it is compared with were.
simulation:
  batch_size: 1
