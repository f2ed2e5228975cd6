# Local defaults, picked up automatically by `snakemake` (the workflow profile).
cores: 2
keep-going: true
printshellcmds: false
rerun-incomplete: true
rerun-triggers: [mtime, params, input, code]
# The ILP scheduler re-solves over every ready job each round: with the study config's 800
# jobs it took 0.3-0.4 of a core on 2 cores, greedy under 0.1 (top, same run, restarted).
scheduler: greedy
