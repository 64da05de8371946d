"""Macro- and micro-mechanical analysis of biaxial runs (paper section 4, Eqs. 13-28).

``frames`` reads run files, ``contacts`` merges disc contacts into body contacts,
``stress`` holds the macro quantities, ``micro`` the contact counts and forces,
``anisotropy`` the stress-force-fabric terms, ``quasistatic`` the evidence that a run is
quasi-static, ``run`` analyses a whole run, ``series`` stores the result per sample,
``replicates`` gives the mean and confidence interval of a sample's replicates, ``table``
gathers the study. The figures and the report that draw and write it up are
:mod:`gsmtools.report`. numpy and h5py only: no LAMMPS, no plotting here.
"""
