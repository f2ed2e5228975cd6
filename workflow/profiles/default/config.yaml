# Local defaults, picked up automatically by `snakemake` (the workflow profile).
cores: 2
keep-going: true
printshellcmds: false
rerun-incomplete: true
rerun-triggers: [mtime, params, input, code]
# The ILP scheduler re-solves over every ready job each round: on the study config (800
# jobs) Snakemake's own process spent 2.8 s of CPU per finished job with it, 1.3 to 2.0 s
# with greedy (the same run, restarted).
scheduler: greedy
