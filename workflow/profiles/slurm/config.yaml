# SLURM profile (pip install snakemake-executor-plugin-slurm==2.8.0, not in environment.txt):
#   snakemake --workflow-profile workflow/profiles/slurm all [--configfile config/smoke.yaml]
# A workflow profile given with --workflow-profile replaces profiles/default, so the
# local defaults that also matter here are repeated below. Every job but `all` is an sbatch
# job; try it on one machine with workflow/scripts/local_slurm.sh.
executor: slurm
jobs: 50                 # SLURM jobs queued or running at once
latency-wait: 60         # shared file systems can show outputs late
rerun-incomplete: true
keep-going: true
rerun-triggers: [mtime, params, input, code]
printshellcmds: false

# Status by squeue: without slurmdbd (AccountingStorageType=accounting_storage/none) sacct
# cannot report job states. squeue sees finished jobs only for MinJobAge seconds after they
# end (default 300; the plugin falls back to sacct when MinJobAge < 3 x the interval below).
# On a cluster with accounting, delete this line or set it to sacct.
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 15
slurm-status-attempts: 5
slurm-keep-successful-logs: true   # .snakemake/slurm_logs/rule_<rule>/<wildcards>/<jobid>.log

# Site settings: the partition (and, where one is required, slurm_account) go here.
default-resources:
  slurm_partition: debug
  mem_mb: 1000
  runtime: 30            # minutes
  tmpdir: system_tmpdir

# Sized from benchmarks/max_rss of the smoke run with headroom for the full config (hundreds of
# views/grasps per object, meshes up to mesh.max_faces). runtime is in minutes.
set-threads:
  preprocess: 1
  catalog: 1
  render: 1
  grasps: 1
  simulate: 1
  templates: 1
  binarize: 1
  split: 1
  sets: 1
  report: 1
  # train: threads come from the config (training.threads), set in rules/train.smk;
  # a value here would override that. Change training.threads instead.
set-resources:
  preprocess: {mem_mb: 2000, runtime: 20}   # decimation of big meshes
  catalog: {mem_mb: 1000, runtime: 10}
  render: {mem_mb: 2000, runtime: 30}
  grasps: {mem_mb: 2000, runtime: 30}
  simulate: {mem_mb: 2000, runtime: 120}    # scales with grasps x trials
  templates: {mem_mb: 2000, runtime: 30}
  binarize: {mem_mb: 2000, runtime: 10}
  split: {mem_mb: 1000, runtime: 10}
  sets: {mem_mb: 8000, runtime: 30}         # holds every object's templates
  train: {mem_mb: 4000, runtime: 60}        # as in rules/train.smk
  report: {mem_mb: 2000, runtime: 15}
