"""A surgeon's task: minimum-jerk segments through waypoints (MODELS.md 5; Flash and Hogan 1985).

``operator.waypoints = [[t, dx, dy], ...]`` (or ``[t, dx, dy, dz]`` on an MJCF arm): tip
targets relative to x_home,
the first at t = 0, times increasing. Between waypoints a and b,
x_d(t) = x_a + (x_b - x_a)(10 s^3 - 15 s^4 + 6 s^5), s = (t - t_a)/(t_b - t_a);
after the last it holds. F* = K_h (x_d(t) - x_home).
"""

from __future__ import annotations

from telesurg.kernel import kernel

NAME = "waypoints"
CODE = 1
COUNT = 0
ROWS = 1  # then COUNT rows of (t, the offset's dim components)


def pack(operator, dim: int = 2) -> list[float]:
    """The intent's parameters [count, then each row's t (s) and offset (dim components, m)].

    A 7-column row gives its first three offsets; its last three are the handle's orientation
    (telesurg.control.task.hand_torque). Two components are (horizontal, vertical) in a 3-D task
    space (telesurg.operator.spatial).
    """
    from telesurg.operator import spatial

    # a 7-column row's last three are the handle's orientation (telesurg.control.task.hand_torque)
    rows = [v for row in operator.waypoints for v in (row[0], *spatial(row[1:4] if len(row) == 7 else row[1:], dim))]
    return [float(len(operator.waypoints)), *rows]


@kernel
def minimum_jerk(s):
    """10 s^3 - 15 s^4 + 6 s^5: position fraction with zero end velocity and acceleration."""
    s3 = s * s * s
    return s3 * (10.0 + s * (-15.0 + 6.0 * s))


@kernel
def target(P, p, t, dim, S, out):
    """x_d(t) - x_home (m) into S[out:out+dim]."""
    n = int(P[p + COUNT])
    rows = p + ROWS
    width = 1 + dim
    last = rows + width * (n - 1)
    if t >= P[last]:
        for i in range(dim):
            S[out + i] = P[last + 1 + i]
        return
    i = 0
    while i < n - 2 and t >= P[rows + width * (i + 1)]:
        i += 1
    a = rows + width * i
    b = a + width
    s = (t - P[a]) / (P[b] - P[a])
    f = minimum_jerk(s)
    for j in range(dim):
        S[out + j] = P[a + 1 + j] + (P[b + 1 + j] - P[a + 1 + j]) * f


@kernel
def intent(P, p, t, kh, dim, S, out):
    """F* = K_h (x_d(t) - x_home) (N) into S[out:out+dim], ``kh`` being K_h (N/m).

    x_d the minimum-jerk path through the waypoints (:func:`target`): MODELS.md section 5,
    ``waypoints`` (Flash and Hogan 1985).
    """
    target(P, p, t, dim, S, out)
    for i in range(dim):
        S[out + i] = kh * S[out + i]
