"""File helpers shared by every stage: atomic HDF5 writes and provenance attributes."""
