"""Planar shape geometry and the shape indexes EI, AI, Rg (paper Eqs. 3-12)."""
