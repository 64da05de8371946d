"""Multisphere (multi-disc) bodies from particle contours, with mass properties of the true polygon."""
