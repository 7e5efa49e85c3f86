# The software of every rule (used with `--software-deployment-method conda`).
# The pip pins are those of environment.txt, line for line
# (tests/workflow/test_dependencies.py checks it). simcore itself is installed by
# simcore.post-deploy.sh, which Snakemake runs in the new environment from the
# working directory (the repository root), so nothing here depends on where
# Snakemake keeps its copy of this file.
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
      - llvmlite==0.50.0
      - numba-cuda==0.30.4
      - nvidia-nvvm==13.5.37
      - nvidia-cuda-nvrtc==13.5.37
      - numpy==2.4.6
      - xarray==2026.9.0
      - netCDF4==1.7.5.1
      - h5py==3.16.0
      - matplotlib==3.11.2
      - networkx==3.6.1
      - scipy==1.17.1
      - PyYAML==6.0.3
      - jsonschema==4.26.0
      - pytest==9.0.3
      - pytest-xdist==3.8.0
      - hypothesis==6.155.2
      - ovito==3.17.2
      - MDAnalysis==2.11.0
