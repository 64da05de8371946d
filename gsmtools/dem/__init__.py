"""The biaxial test in LAMMPS (DESIGN.md section 6): samples, the packing and shearing stages, their run files.

Samples: ``sample`` (the data model and its file), ``placement`` (bodies placed without
overlap), ``plot`` (the sample and run pictures). Stages: ``params`` (each stage's
parameters from the config), ``timestep`` (critical timestep, inertial number), ``deck``
(LAMMPS input from ``templates/``), ``simulation`` (a running assembly under MPI),
``damping`` and ``plugins`` (body-level local damping, the compiled plugin in ``cxx/``),
``servo`` (the walls), ``guards`` (stops a run gone wrong), ``stages`` (the packing and
shearing loops), ``state`` (the assembly between runs). Running: ``driver`` (the program
``mpirun`` starts), ``launch`` (starts it through a given launcher), ``checkpoint``
(resumable stages), ``lammps_env`` (the MPI library the wheel needs). Files: ``runfile``
(one HDF5 file per stage), ``export`` (its frames for OVITO and ParaView). Only ``plot``
imports matplotlib; the driver loads neither matplotlib nor OpenCV nor torch.
"""
