# The same software as environment.txt, for `snakemake --use-conda` on machines with conda.
# The default set-up (workflow/scripts/setup.sh) uses a virtual environment instead.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../../environment.txt
      - -e ../..
