"""``python -m telesurg``: the ``telesurg`` command."""

from telesurg.cli import exit_main

if __name__ == "__main__":  # imported (by Sphinx's autosummary, say), it runs nothing
    exit_main()
