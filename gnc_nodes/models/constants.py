"""Physical constants (SI units)."""

#: Newtonian constant of gravitation [m^3 kg^-1 s^-2] (CODATA 2018, rounded).
G = 6.674e-11

#: Value used throughout Broschart (2006) [m^3 kg^-1 s^-2]; pass as ``G=`` to reproduce
#: the thesis numbers (notes §0, §6).
G_BROSCHART_2006 = 6.67e-11

#: Seconds per hour and per day [s].
HOUR = 3600.0
DAY = 86400.0
