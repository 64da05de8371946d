"""Particle recognition: masks to contours (and, later, detection and segmentation)."""
