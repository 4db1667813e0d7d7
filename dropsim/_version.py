"""dropsim's version string, read from the installed distribution's metadata.

A module of its own, so that a module reading the version (a campaign's identity, a
report's footer) does not import the package's top.
"""

from __future__ import annotations

from importlib.metadata import version

__all__ = ["__version__"]

__version__: str = version("dropsim")
