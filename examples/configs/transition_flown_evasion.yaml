# Issue 21/25, session 19: among movers, the failure transition's hold point, once threatened
# by a predicted mover in the straight-move model, is decided again by the transition's flown
# search (9 candidate hold points flown ahead from the current state) instead of moved by that
# model.  Warehouse cases 36, 85, 148 and 192 struck after the straight-move re-evasion
# overrode a flown choice that was clear (docs/reliability.md, "The warehouse mission campaign,
# all 200").
planner:
  transition_flown_evasion: true
