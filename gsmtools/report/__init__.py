"""Figures and the study report, drawn from the analysis files (:mod:`gsmtools.analysis`): ``figures``
(the study figures, Figs. 13-22, roses, force chains), ``clump_errors`` (the DEM bodies against
their contours), ``page`` (the HTML report), ``names`` (the figure names, for the workflow without
matplotlib)."""
