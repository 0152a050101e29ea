"""The ``mauav`` command line."""

from mauav.cli.main import main

__all__ = ["main"]
