# Issue 21, session 20: the three levers measured on the mover study's 20 struck ids,
# together - the transition's flown re-evasion (transition_flown_evasion.yaml), holds out
# of the movers' lanes (hold_out_of_lanes.yaml) and swing-checked four-rotor holds
# (flown_exposure.yaml); docs/planning.md, "Session 20".
planner:
  transition_flown_evasion: true
  hold_out_of_lanes: true
  flown_exposure: true
