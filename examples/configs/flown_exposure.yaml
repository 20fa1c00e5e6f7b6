# Issue 21, session 20: a four-rotor hold or evasion among movers has room for the swing of a
# loss when the swing predicted from every 0.1 s of its flown candidate flight (the swing
# library, as the route's exposure is computed) keeps planner.exposure_margin from the
# pillars, the walls and the movers' predictions - instead of the hull keeping the hover
# excursion from the pillars and walls at its end.  All 7 pillar and wall strikes of the
# mover study in the failure transition followed a loss in a state that was itself exposed
# (loss_state_exposed; 62 of the 200 missions lost a rotor in such a state, docs/planning.md
# "Session 20").
planner:
  flown_exposure: true
