"""The package version, on its own so any module may import it without importing the package's API."""

__version__ = "0.1.0"
