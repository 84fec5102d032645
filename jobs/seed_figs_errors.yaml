# The seed's Figs 3-6 with an error bar on every friction point: jobs/seed_figs.yaml with
# contact.error_estimate: refine (each result's error from refining the harmonics and the mesh;
# README, "The error of a friction result"). Slower than jobs/seed_figs.yaml: every task also runs its
# loops on twice the harmonics and assembles its harmonics on a mesh with 4/3 the front elements.
#   python -m bie_mpi.sweep list jobs/seed_figs_errors.yaml --dry-run
#   python -m bie_mpi.sweep run jobs/seed_figs_errors.yaml --jobs 2 --ranks 1   (5.4 GB per process; 37:58 at estimate version 2 on a 59 GF/s core, 1:32 at version 3 on a 14 GF/s one)
#   python -m bie_mpi.sweep merge jobs/seed_figs_errors.yaml results/seed_figs_errors.h5
#   python postprocess/figs3to6.py results/seed_figs_errors.h5
base: ../cases/penny.yaml
vary:
  crack.b: [1.0, 0.5]
  load.k2a: {start: 0.0, stop: 6.0, step: 0.1}
friction: [null, 0.02, 0.3]
contact: {normal_pressure: 1.0, tol: 3.0e-5, error_estimate: refine}
output: ../results/seed_figs_errors
