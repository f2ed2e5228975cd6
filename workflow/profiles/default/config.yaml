# Local defaults, picked up automatically by `snakemake` (the workflow profile).
cores: 2
keep-going: true
printshellcmds: false
rerun-incomplete: true
rerun-triggers: [mtime, params, input, code]
