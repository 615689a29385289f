"""Hand-worked net inputs that land exactly on a threshold (SPEC §2.3, §6.8), shared by the JAX
tissue tests and the NumPy reference tests.

Every weight is −0.75 and ``n`` states are on, so the net input is ``x = −0.75·n / n = −0.75``
exactly; a division ``(−0.75·n) · (1/n)`` with a rounded reciprocal can miss it by an ulp (the
issue's bug: ``n = 7`` gave −0.75000006, so ``down`` with θ1 = −0.75 fired).
"""

from antjax.reference.tissue import DITCH, DOWN, MOUND, UP

WEIGHT = -0.75
COUNTS = (3, 5, 6, 7, 9)  # on-states: reciprocals 1/3, 1/5, 1/6, 1/7, 1/9 are inexact in binary

# (fn, (θ1, θ2), output at x = −0.75): at each threshold, and one grid step beside it.
AT_THRESHOLD = [
    (DOWN, (-0.75, 0.5), 0),  # down(x) = 0 iff x ≥ θ1: x = θ1
    (DOWN, (-0.7421875, 0.5), 1),  # x < θ1 = −0.75 + 1/128
    (UP, (0.5, -0.75), 0),  # up(x) = 0 iff x ≤ θ2: x = θ2
    (UP, (0.5, -0.7578125), 1),  # x > θ2 = −0.75 − 1/128
    (DITCH, (-0.75, 0.5), 0),  # ditch(x) = 0 iff lo ≤ x < hi: x = lo
    (DITCH, (0.5, -0.75), 0),  # the same, thresholds swapped
    (DITCH, (-1.0, -0.75), 1),  # x = hi
    (DITCH, (-0.75, -1.0), 1),  # x = hi, swapped
    (MOUND, (-0.75, 0.5), 0),  # mound(x) = 1 iff lo < x ≤ hi: x = lo
    (MOUND, (0.5, -0.75), 0),  # x = lo, swapped
    (MOUND, (-1.0, -0.75), 1),  # x = hi
    (MOUND, (-0.75, -1.0), 1),  # x = hi, swapped
    (DITCH, (-0.75, -0.75), 1),  # lo = hi = x: the ditch interval is empty
    (MOUND, (-0.75, -0.75), 0),  # ... and so is the mound interval
]

# Sensor bits in the 3 × 3 window of tissue site (x, y) = (1, 1): positions 0..2, 8..10, 16..18.
WINDOW_BITS = (0, 1, 2, 8, 9, 10, 16, 17, 18)
# Other sensor bits, outside that window (the bias bit 40 last).
OTHER_BITS = (3, 4, 5, 11, 12, 13, 20, 30, 40)
