"""gsmtools: gravel-sand mixtures from photographs to DEM micromechanics.

The package is layered so that the flow is one-way: ``shapes`` and ``config`` at the
ground, then ``io``, ``clumps``, ``library``, ``recognition``, ``scenes``, ``analysis``,
``dem``, ``report`` and the ``cli`` on top. Heavy imports (torch, cv2, lammps) stay out
of every ``__init__``.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("gsmtools")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"
