# contact.lift: 2 at the seed sweep's largest error bar (results/seed_figs_errors, version 3: the penny at k2a 5.6,
# kτ 0.3, K_II ± 3.68 %), with the estimate's bars (contact.error_estimate: refine), the sweep's settings otherwise;
# benchmarks/lift_band.yaml has the same point with contact.lift: 1. Not run here: the dry run estimates 29 GiB per
# rank (the estimate's finer mesh, n_front 88, lifts k = 7 and 9 to n_front 232: 16 200 unknowns per lifted order,
# each on one rank), beyond this 24 GiB machine; a node with ≥ 64 GB runs it.
#   python -m bie_mpi.sweep list benchmarks/lift2_band.yaml --dry-run
#   mpirun -n 2 python -m bie_mpi.sweep task benchmarks/lift2_band.yaml 0
base: ../cases/penny.yaml
vary:
  load.k2a: [5.6]
friction: [0.02, 0.3]
contact: {normal_pressure: 1.0, tol: 3.0e-5, error_estimate: refine, lift: 2}
output: ../results/lift2_band
