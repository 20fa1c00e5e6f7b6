"""rotorloss_drake: flying, and replanning for, a quadrotor that has lost one, two or three
rotors - built on Drake.  See README.md; the command line is :mod:`rotorloss_drake.cli`."""
