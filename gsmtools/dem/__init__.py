"""LAMMPS environment and, later, DEM samples, decks and runs."""
