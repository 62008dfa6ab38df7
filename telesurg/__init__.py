"""telesurg: a MuJoCo testbed for bilateral tele-surgery over a delayed network."""

__version__ = "0.1.0"
