# Snakemake profile for a SLURM cluster: `snakemake --profile profiles/slurm`.
# Needs the executor plugin: python -m pip install -e ".[cluster]".
#
# Set your cluster's partition and account ONCE, in default-resources below
# (slurm_partition, slurm_account); everything else is chosen for this workflow.

executor: slurm              # snakemake-executor-plugin-slurm submits each job with sbatch
jobs: 50                     # jobs queued at once: enough for 8 samples x stages, polite to the scheduler
latency-wait: 60             # seconds to wait for outputs on shared file systems that lag (NFS, Lustre)
printshellcmds: true         # the sbatch'd command appears in the log of each job
show-failed-logs: true       # print the log of a failed job
rerun-incomplete: true       # a job killed by the scheduler (time limit) is rerun cleanly
restart-times: 1             # one retry for transient node failures; a real error fails twice and stops
rerun-triggers: [mtime, params, input, software-env, code]

default-resources:
  slurm_partition: ""        # <- your partition, e.g. "compute"; "" lets SLURM use its default
  slurm_account: ""          # <- your account, if your cluster requires one
  mem_mb: 2000               # light per-material jobs (scenes, contours, libraries) fit in 2 GB
  runtime: 20                # minutes; the light jobs take seconds to a few minutes
  tasks: 1                   # one process unless a rule asks for MPI ranks
  mpi: "srun"                # MPI rules launch LAMMPS with srun inside their allocation

set-resources:
  library_stats:
    runtime: 10              # one small plotting job over all libraries
