# The software of every rule (used with `--software-deployment-method conda`).
# It mirrors the pins of environment.txt; simcore itself is installed from
# this checkout.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pip:
      - snakemake==9.27.1
      - snakemake-executor-plugin-slurm==2.8.0
      - numba==0.68.1
      - numba-cuda==0.30.4
      - numpy==2.4.6
      - xarray==2026.9.0
      - netCDF4==1.7.5.1
      - matplotlib==3.11.2
      - networkx==3.6.1
      - PyYAML==6.0.3
      - jsonschema==4.26.0
      - -e ../..
