"""Shape libraries: HDF5 store, range queries, DXF export and statistics (paper 2.3)."""
