"""A surgeon's task: minimum-jerk segments through waypoints (MODELS.md 5; Flash and Hogan 1985).

``operator.waypoints = [[t, dx, dy], ...]``: tip targets relative to x_home,
the first at t = 0, times increasing. Between waypoints a and b,
x_d(t) = x_a + (x_b - x_a)(10 s^3 - 15 s^4 + 6 s^5), s = (t - t_a)/(t_b - t_a);
after the last it holds. F* = K_h (x_d(t) - x_home).
"""

from __future__ import annotations

from telesurg.kernel import kernel

NAME = "waypoints"
CODE = 1
COUNT = 0
ROWS = 1  # then COUNT rows of (t, dx, dy)


def pack(operator) -> list[float]:
    rows = [v for row in operator.waypoints for v in row]
    return [float(len(operator.waypoints)), *rows]


@kernel
def minimum_jerk(s):
    """10 s^3 - 15 s^4 + 6 s^5: position fraction with zero end velocity and acceleration."""
    s3 = s * s * s
    return s3 * (10.0 + s * (-15.0 + 6.0 * s))


@kernel
def target(P, p, t):
    """x_d(t) - x_home (m)."""
    n = int(P[p + COUNT])
    rows = p + ROWS
    last = rows + 3 * (n - 1)
    if t >= P[last]:
        return P[last + 1], P[last + 2]
    i = 0
    while i < n - 2 and t >= P[rows + 3 * (i + 1)]:
        i += 1
    a = rows + 3 * i
    b = a + 3
    s = (t - P[a]) / (P[b] - P[a])
    f = minimum_jerk(s)
    return P[a + 1] + (P[b + 1] - P[a + 1]) * f, P[a + 2] + (P[b + 2] - P[a + 2]) * f


@kernel
def intent(P, p, t, kh):
    dx, dy = target(P, p, t)
    return kh * dx, kh * dy
