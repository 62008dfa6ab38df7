"""A user's own components, imported by path in tests/test_user_components.py.

``controller.law = "user_components:MyLaw"`` with ``[controller.custom]``
holding its parameters; the python engine constructs one per side as
``MyLaw(params, context)`` and calls ``message`` then ``torque`` once per step.
"""


class MyLaw:
    """P+d without gravity compensation: tau = K (q_j,received - q) - B q'; the message is q."""

    def __init__(self, params: dict, context) -> None:
        self.k = float(params.get("stiffness", 40.0))
        self.b = float(params.get("damping", 6.0))
        self.side = context.role
        self.shapes: set[int] = set()  # len(received) seen, for the test

    def message(self, q, dq, received):
        self.shapes.add(len(received))
        return (q[0], q[1])  # shorter than four: the engine pads with zeros

    def torque(self, q, dq, received):
        self.shapes.add(len(received))
        return (self.k * (received[0] - q[0]) - self.b * dq[0], self.k * (received[1] - q[1]) - self.b * dq[1])


class EstimatingLaw(MyLaw):
    """MyLaw with an (unused) theta_hat, which the log then carries."""

    theta_hat = (0.1, 0.2, 0.3)


class NoTorque:
    def __init__(self, params, context) -> None:
        pass

    def message(self, q, dq, received):
        return (0.0, 0.0, 0.0, 0.0)


not_a_class = 3
