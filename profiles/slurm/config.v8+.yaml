# Snakemake profile for a SLURM cluster: `snakemake --profile profiles/slurm`.
# Needs the executor plugin: python -m pip install -e ".[cluster]".
# Run it from a login node, inside tmux/screen: Snakemake submits and watches the jobs.
#
# ---- YOUR CLUSTER: set these two, nothing else is site-specific --------------------------------
# Uncomment and set slurm_partition / slurm_account under default-resources below. Left unset,
# SLURM uses its default partition and the plugin guesses your account (or pass --slurm-no-account).
# --------------------------------------------------------------------------------------------------
#
# Tested on a one-node cluster (tests/cluster/test_slurm.py) with snakemake-executor-plugin-slurm
# 2.8; clusters without an accounting database also need --slurm-status-command squeue.

executor: slurm              # snakemake-executor-plugin-slurm submits each job (or group) with sbatch
jobs: 50                     # jobs queued at once: eight samples x two MPI stages, polite to the scheduler
cores: 2                     # CPUs of one group job (below): its members run two at a time; also caps
                             # `threads` (MPI rules set cpus_per_task, threaded rules should too)
latency-wait: 60             # seconds to wait for outputs on shared file systems that lag (NFS, Lustre)
printshellcmds: true         # the command of each job appears in its log
show-failed-logs: true       # print the log of a failed job
rerun-incomplete: true       # a job killed by the scheduler (time limit) is rerun cleanly
restart-times: 1             # one retry for a transient node failure; a real error fails twice and stops
rerun-triggers: [mtime, params, input, software-env, code]  # as profiles/local: a knob reruns what it feeds
slurm-logdir: logs/slurm     # sbatch output of every job, next to the rule logs (failed jobs' kept)

default-resources:
  # slurm_partition: "compute"   # <- YOUR partition (SLURM's default partition when unset)
  # slurm_account: "myproject"   # <- YOUR account, if your cluster charges one
  mem_mb: 2000               # the light per-material and per-sample jobs fit in 2 GB
  runtime: 20                # minutes; light jobs take seconds to a few minutes
  cpus_per_task: 1           # every rule but the MPI ones is single-threaded

set-resources:
  # The two LAMMPS stages are MPI jobs: `tasks` ranks of one CPU each (the rank count is the
  # study's dem.mpi_tasks; config/paper.yaml asks for 16, about 1e4 discs per rank:
  # docs/cluster.md). The `mpi` resource makes the plugin submit with --ntasks and leave the launch
  # to the rule's own command:
  #   srun --mpi=pmi2 -n TASKS python -m gsmtools.dem.driver ...
  # srun, not the mpich wheel's mpirun: srun places the ranks on the CPUs SLURM gave the job
  # (on every node of a multi-node job) and SLURM cleans them up; --mpi=pmi2 because the wheel's
  # MPICH speaks PMI-2 (with plain srun on a cluster whose MpiDefault is none, every rank would
  # be a separate 1-rank run: the driver refuses that). Where a cluster lacks the pmi2 plugin,
  # set mpi to the absolute path of the environment's mpirun, which launches through srun itself.
  # --kill-on-bad-exit=1: a rank that dies ends the step at once, so the job fails and is retried
  # (restart-times) instead of its other ranks waiting for it until the time limit (a rank failing
  # in MPI_Init under srun, now and then on the one-node test cluster, left the other waiting 11 min).
  pack:
    mpi: "srun --mpi=pmi2 --kill-on-bad-exit=1"
    cpus_per_task: 1         # one CPU per rank (the rule's `threads` count ranks on a workstation)
    mem_mb: 4000             # a paper-scale sample (1.4e5-1.6e5 discs) needs well under 1 GB; head room for the run file
    runtime: 180             # minutes: paper-scale packing on 16 ranks estimated at 0.3 h (docs/cluster.md,
                             # bench/results/cluster_scaling.md); its step count is an estimate, hence the room.
                             # A job cut off at its limit resumes from its checkpoint (restart-times above)
  shear:
    mpi: "srun --mpi=pmi2 --kill-on-bad-exit=1"
    cpus_per_task: 1
    mem_mb: 4000
    runtime: 180             # minutes: paper-scale shearing to 30 % at 0.0833 /s on 16 ranks estimated at 1.1 h
  # A threaded rule (recognition training, when it lands) gets its CPUs here, e.g.
  #   train_detector: {cpus_per_task: 8, mem_mb: 16000, runtime: 240}

# Small jobs travel together: each group is one sbatch job, so the cluster sees four jobs in a
# row per sample (prepare, pack, shear, post), not one per rule, material and sample.
# group-components puts that many connected pieces of a group (one per sample) into one job.
# ---- A NEW SHORT RULE: add one line `- RULE=GROUP` here (heavy rules stay out) --------------------
groups:
  - scenes=prepare           # per material: scenes -> contours -> library -> sheet, clumps; Fig. 11
  - detections=prepare       # detector + U-Net inference with the shipped weights (seconds)
  - contours=prepare         # joins the materials, each sample hangs off its clumps: one job
  - library=prepare
  - library_sheet=prepare
  - library_stats=prepare
  - clumps=prepare
  - clump_errors=prepare     # the per-body clump errors of every material, one figure
  - sample=prepare           # per sample: generation (2.5 s at paper scale) and the two stage-parameter files
  - pack_params=prepare
  - shear_params=prepare
  - run_figure=post          # after shearing: figures, analysis, table, report
  - sample_figures=post
  - analysis=post
  - analysis_table=post      # the table, study figures and report join every sample into one job
  - study_figures=post
  - report=post
group-components:
  - post=8                   # every sample's post-processing in one job (should the joining rules go)
