"""One direction of the network, packet by packet (MODELS.md section 2), in kernel form.

Each step k, in this order (the loop's, both engines):

1. :func:`receive` -- the packets that became playable at k (arrival step
   s + D_s <= k and, with a playout buffer, s <= k - N_p) are offered; the
   receiver keeps the one with the largest send step s if it is newer than
   what it holds ("keep latest");
2. the laws compute their messages from what is held;
3. :func:`send` -- if k is a multiple of the send period P, packet k leaves
   with the sender's payload. Its delay is D_k = max(D_min, round((T(t_k) +
   J_k) / dt)) steps, T(t) = base + A sin(2 pi f t), J_k the packet's drawn
   jitter (or its traced delay, with base and A zero), D_min = 1 for wave
   variables, else 0; a drawn NaN is a lost packet. A packet playable at k
   itself (zero delay, no playout) is held at once;

The held sample's age k - s is accounted by the loop (telesurg.metrics).
Before anything is held the receiver holds the t = 0 payload (wave: the zero
wave), with send step 0 for its age.

Packets are bucketed by the step they become playable at, so each step costs
O(1) whatever the jitter: ``BUCKET_MAX[e mod R]`` keeps the newest packet
playable at e, ``BUCKET_COUNT`` how many. R exceeds the largest delay (in
steps, playout included), so a bucket is always emptied before it is reused;
payloads wait in a ring of CAPACITY packets for the same reason.
"""

from __future__ import annotations

import math

from telesurg.kernel import kernel

#: Doubles per payload of the paper's planar2 arms: the message (4), the sender's q (2) and tip (2).
#: In general a payload is telesurg.layout.payload_width(n, dim) doubles, P[p + WIDTH].
PLANAR_WIDTH = 8

# Parameters
(DRAWN, BASE, AMPLITUDE, FREQUENCY, DT, PERIOD, PLAYOUT, MIN_STEPS, LAST_STEP, BUCKETS, CAPACITY,
 DRAWS, NDRAWS, WIDTH) = range(14)
PARAMS = 14

# State
(HELD_STEP, SENT, LOST, ARRIVED, HELD_COUNT, HELD_AT) = range(6)
HELD = 6  # the held payload (width doubles)


def counters(width: int) -> int:
    """Where the buckets start in the state: after the held payload."""
    return HELD + width


def state_size(buckets: int, capacity: int, width: int) -> int:
    """Doubles in a direction's state: the counters and the held payload, two per bucket, the payload ring.

    ``buckets`` the bucket ring's length R, ``capacity`` the payloads the ring holds, ``width`` the
    doubles per payload.
    """
    return counters(width) + 2 * buckets + capacity * width


def initial_state(buckets: int, capacity: int, width: int) -> list[float]:
    """A direction's state at t = 0: nothing held (held step -1), no packet counted, every bucket empty (-1)."""
    state = [0.0] * state_size(buckets, capacity, width)
    state[HELD_STEP] = -1.0
    state[HELD_AT] = -1.0
    for i in range(buckets):
        state[counters(width) + i] = -1.0  # BUCKET_MAX: empty
    return state


@kernel
def receive(P, p, S, s, k):
    """Offer the packets that became playable at step k; keep the newest."""
    buckets = int(P[p + BUCKETS])
    c = s + HELD + int(P[p + WIDTH])
    slot = k % buckets
    newest = S[c + slot]
    if newest >= 0.0:
        if newest > S[s + HELD_STEP]:
            hold(P, p, S, s, newest, k)
        S[c + slot] = -1.0
        S[c + buckets + slot] = 0.0


@kernel
def hold(P, p, S, s, send_step, k):
    """Hold packet send_step at step k: copy its payload out of the ring.

    A packet held earlier in the same step k (received at k, then superseded by
    packet k itself, playable at once) was never the one held at k: it is
    stale, so it no longer counts as held.
    """
    capacity = int(P[p + CAPACITY])
    width = int(P[p + WIDTH])
    packet = int(send_step) // int(P[p + PERIOD])
    ring = s + HELD + width + 2 * int(P[p + BUCKETS]) + (packet % capacity) * width
    for i in range(width):
        S[s + HELD + i] = S[ring + i]
    if S[s + HELD_AT] == float(k):
        S[s + HELD_COUNT] -= 1.0
    S[s + HELD_STEP] = send_step
    S[s + HELD_AT] = float(k)
    S[s + HELD_COUNT] += 1.0


@kernel
def packet_delay(P, p, D, d, k):
    """D_k in steps for the packet sent at step k, or -1 if it is lost."""
    dt = P[p + DT]
    t = k * dt
    delay = P[p + BASE]
    if P[p + AMPLITUDE] != 0.0:  # skipping an exact zero term changes no bit
        delay = delay + P[p + AMPLITUDE] * math.sin(2.0 * math.pi * P[p + FREQUENCY] * t)
    if P[p + DRAWN] != 0.0:
        packet = k // int(P[p + PERIOD])
        if packet >= int(P[p + NDRAWS]):
            packet = packet % int(P[p + NDRAWS])  # traces are cycled
        jitter = float(D[d + int(P[p + DRAWS]) + packet])
        if jitter != jitter:  # NaN: lost
            return -1
        delay = delay + jitter
    steps = round(delay / dt)
    low = int(P[p + MIN_STEPS])
    return steps if steps > low else low


@kernel
def send(P, p, D, d, S, s, k, B, b):
    """Send packet k, the payload B[b:b+width], if k is a send step; hold it at once if it is playable now."""
    if k % int(P[p + PERIOD]) != 0:
        return
    S[s + SENT] += 1.0
    steps = packet_delay(P, p, D, d, k)
    if steps < 0:
        S[s + LOST] += 1.0
        return
    last = int(P[p + LAST_STEP])
    if k + steps <= last:
        S[s + ARRIVED] += 1.0
    playout = int(P[p + PLAYOUT])
    playable = k + (steps if steps > playout else playout)
    if playable > last:
        return  # never playable within the run
    buckets = int(P[p + BUCKETS])
    capacity = int(P[p + CAPACITY])
    width = int(P[p + WIDTH])
    c = s + HELD + width
    ring = c + 2 * buckets + ((k // int(P[p + PERIOD])) % capacity) * width
    for i in range(width):
        S[ring + i] = B[b + i]
    if playable == k:
        hold(P, p, S, s, float(k), k)
        return
    slot = playable % buckets
    if float(k) > S[c + slot]:
        S[c + slot] = float(k)
    S[c + buckets + slot] += 1.0


@kernel
def hold_initial(S, s, B, b, width, zero_message, message_width):
    """Before anything is held: the t = 0 payload B[b:b+width]; with ``zero_message`` (wave variables)
    its first message_width entries are the zero wave instead."""
    for i in range(width):
        S[s + HELD + i] = 0.0 if zero_message and i < message_width else B[b + i]
