"""gsmtools: gravel-sand mixtures from photographs to DEM micromechanics.

The package is layered so that imports flow one way, each floor using only those below it:
``shapes``, ``config`` and ``run_digest`` (a run's settings as a digest) at the ground; ``io``;
``library`` and ``scenes``; ``clumps`` (from library records) and ``recognition`` (trained on
scenes); ``analysis``; ``dem`` (its quasi-static evidence from the analysis); ``report``; and on
top ``pipeline`` (one function per workflow rule), ``cli`` and ``doctor``. Heavy imports (torch,
cv2, lammps) stay out of every ``__init__``.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("gsmtools")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"
