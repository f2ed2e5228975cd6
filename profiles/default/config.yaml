# Local defaults, loaded by every `snakemake` run of this workflow: Snakemake picks up
# profiles/default/ beside the Snakefile by itself (`--workflow-profile none` turns it off;
# another --workflow-profile, e.g. workflow/profiles/slurm, replaces it).
cores: 2
keep-going: true
printshellcmds: false
rerun-incomplete: true
rerun-triggers: [mtime, params, input, code]
# The ILP scheduler re-solves over every ready job each round, so on a large DAG (the study
# config's) Snakemake's own process spends more CPU per finished job with it than with
# greedy (docs/benchmarks.md, "Scheduler").
scheduler: greedy
# Snakemake re-enters its scheduling loop once a max-jobs-per-timespan window (default 100/1s)
# even when no job has finished, and each pass stats every waiting job's inputs: a third of a
# core on the study. Once per 10 s costs about a tenth of that and at most one window of wall
# time a run (benchmarks/bench_scheduler.py, docs/benchmarks.md "Scheduler").
max-jobs-per-timespan: 1000/10s
