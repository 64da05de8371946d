"""Synthetic scenes of ballast, cobble and sand with exact ground truth."""
