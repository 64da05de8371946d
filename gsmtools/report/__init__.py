"""Figures and the study report, drawn from the analysis files (:mod:`gsmtools.analysis`)."""
