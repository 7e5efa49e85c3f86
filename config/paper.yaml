# The paper's grid (Sherman, Paley & Wereley, SMASIS 2011): four system
# sizes, the paper's physics and time span, float32 on a GPU.
#   snakemake --configfile config/paper.yaml --profile workflow/profiles/slurm
#   snakemake --configfile config/paper.yaml --profile workflow/profiles/gpu-local
study: paper

sweep:
  N: [1380, 10480, 103100, 1000000]
  # The paper prints results only at 200 and 500 1/s; the rest of this grid
  # (50, 100, 1000) is our choice, to give Figs. 4, 6 and 8 their x axis.
  shear_rate: [50, 100, 200, 500, 1000]   # [1/s]

fixed:
  phi: 0.25
  a: 3.5e-6                 # [m]
  H0: 1.0e+5                # [A/m]
  eta: 0.25                 # [Pa s]
  k_rep: 20.0
  cutoff: 8.0               # R_c in radii
  contact: 2.2              # in radii
  dipole_model: mutual
  dipole_iterations: 3      # three mutual-dipole sweeps
  repulsion_Q: contact
  dt: 5.0e-8                # [s]
  t_end: 2.0e-3             # [s], 40000 steps
  seed: 0
  backend: cuda
  precision: float32        # as on the paper's GTX 480
  metrics_every: 100        # one sample every 5 us
  checkpoint_every: 2000    # a run killed by a time limit resumes from here

snapshots: first_last
steady_fraction: 0.5

bench:
  N: [1380, 10480, 103100, 1000000]
  steps: 50
  repeats: 5
  backend: cuda
  precision: float32
