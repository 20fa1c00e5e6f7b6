"""Planning: worlds, collision checking, RRT_FLY (no pydrake) and the
simulator-backed steering function (pydrake)."""
