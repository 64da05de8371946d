# The software every rule of this workflow runs with: Python and the gsmtools package of this
# repository, which brings its pinned stack from pyproject.toml (numpy, h5py, OpenCV, torch 2.13.0
# CPU, the LAMMPS wheel with MPI through the mpich wheel, mpi4py, snakemake).
#
# Without --use-conda (the README's way, `make demo`) the rules run in the environment snakemake
# runs in, which `python -m pip install -e ".[test]"` made: this file then only documents it.
# With `snakemake --use-conda` Snakemake builds this environment once and runs every rule in it.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python =3.11
  - pip
  - pip:
      - ../..  # this repository (the folder two levels above workflow/envs/)
