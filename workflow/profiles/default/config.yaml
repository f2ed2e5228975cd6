# Local defaults: `snakemake --workflow-profile workflow/profiles/default ...` (Snakemake
# looks for profiles/default beside the Snakefile only, so name it).
cores: 2
keep-going: true
printshellcmds: false
rerun-incomplete: true
rerun-triggers: [mtime, params, input, code]
# The ILP scheduler re-solves over every ready job each round, so on a large DAG (the study
# config's) Snakemake's own process spends more CPU per finished job with it than with
# greedy (docs/benchmarks.md, "Scheduler").
scheduler: greedy
