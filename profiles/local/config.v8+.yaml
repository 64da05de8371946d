# Snakemake profile for a laptop or workstation: `snakemake --profile profiles/local`.
# The plain `snakemake --cores 2` of the README needs no profile; this one adds the
# conveniences below. Runtime settings live here, the study lives in config/.

cores: 2                     # a laptop: both cores; LAMMPS runs take `tasks` of them each
printshellcmds: true         # show each command so a failed one can be rerun by hand
show-failed-logs: true       # print the log of a failed rule instead of only its path
rerun-incomplete: true       # a run cut off midway (laptop lid closed) restarts its job cleanly
rerun-triggers: [mtime, params, input, software-env, code]  # a changed knob reruns only what it feeds
keep-going: false            # stop at the first failure: the error is easier to read
