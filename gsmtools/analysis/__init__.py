"""Macro- and micro-mechanical analysis of biaxial runs (paper section 4, Eqs. 13-28).

``frames`` reads run files, ``contacts`` merges disc contacts into body contacts,
``stress`` holds the macro quantities, ``micro`` the contact counts and forces,
``anisotropy`` the stress-force-fabric terms, ``run`` analyses a whole run, ``series``
stores the result per sample, ``table`` gathers the study, ``figures`` and ``report``
draw and write it up. numpy, h5py and matplotlib only: no LAMMPS here.
"""
