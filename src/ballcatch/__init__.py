"""ballcatch: a testbed for robots that catch thrown balls.

Units are SI (m, s, rad) everywhere; degrees only at the user interface.
World frame = robot base frame: origin at the arm's base on the floor, z up,
the thrower on the +y side, balls flying towards -y.
"""

__version__ = "0.1.0"
