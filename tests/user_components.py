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


class NumpyLaw(MyLaw):
    """MyLaw returning NumPy arrays, with a NumPy theta_hat: any sequence of numbers will do."""

    def __init__(self, params: dict, context) -> None:
        import numpy as np

        super().__init__(params, context)
        self.theta_hat = np.array([0.1, 0.2, 0.3])

    def message(self, q, dq, received):
        import numpy as np

        return np.asarray(super().message(q, dq, received))

    def torque(self, q, dq, received):
        import numpy as np

        return np.asarray(super().torque(q, dq, received))


class ScalarTissue:
    """A tissue whose force is one number, not (Fx, Fy): a mistake the loop must name."""

    def __init__(self, params, context) -> None:
        self.k = params["stiffness"]  # KeyError when [tissue.custom] lacks it

    def force(self, t, tip, tip_velocity):
        return 1.0


class OneArgument:
    """A law whose __init__ takes the wrong arguments."""

    def __init__(self, params) -> None:
        pass

    message = MyLaw.message
    torque = MyLaw.torque


class FailingLaw(MyLaw):
    def torque(self, q, dq, received):
        raise KeyError("stiffness")


class SwitchingLaw(MyLaw):
    """Replaces its own torque after 10 calls, and answers in generators: both as a plain object would."""

    def __init__(self, params, context) -> None:
        super().__init__(params, context)
        self.calls = 0

    def torque(self, q, dq, received):
        self.calls += 1
        if self.calls == 10:
            self.torque = self.zero
        return (float(v) for v in super().torque(q, dq, received))

    def zero(self, q, dq, received):
        return map(float, (0.0, 0.0))


class ScalarMessage(MyLaw):
    def message(self, q, dq, received):
        return q[0]


class LateFailingLaw(MyLaw):
    def torque(self, q, dq, received):
        self.steps = getattr(self, "steps", 0) + 1
        if self.steps > 4500:  # t = 4.5 s at 1 ms
            raise RuntimeError("late failure")
        return super().torque(q, dq, received)
