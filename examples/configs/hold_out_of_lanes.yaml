# Issue 21, session 20: holds and evasions among movers out of the movers' lanes.  Among
# the candidate hold points the straight-move model finds clear, those whose hull keeps
# delta + mover_margin from the whole line each mover was seen moving along come first (a
# shuttle comes back along its line, from ends the vehicle does not know); the flown check
# still decides among them.  Mover-study cases 90 and 110 were struck after holds chosen in
# a shuttle's lane, clear for the 4.5 s the check looks ahead (docs/planning.md, "Session 20").
planner:
  hold_out_of_lanes: true
