# The seed's Figs 3-6: |K_II/K_st| at beta = 0 and |K_III/K_st| at beta = 90 deg against k2a,
# a/b = 1 and 2, curves: no contact, k_tau = 0.02 and 0.3 (q_n = 1, tau = 1: g/tau = k_tau).
# One task per (b, k2a): its three friction values share the assembled and factorised harmonics.
#   python -m bie_mpi.sweep list jobs/seed_figs.yaml --dry-run
#   python -m bie_mpi.sweep run jobs/seed_figs.yaml --jobs 1 --ranks 2      (or jobs/sweep.sbatch)
#   python -m bie_mpi.sweep merge jobs/seed_figs.yaml results/seed_figs.h5
#   python postprocess/figs3to6.py results/seed_figs.h5
base: ../cases/penny.yaml
vary:
  crack.b: [1.0, 0.5]
  load.k2a: {start: 0.0, stop: 6.0, step: 0.1}
  mesh.element: [constant]         # friction: the first version's family until harmonics are resolved per harmonic (README)
  mesh.n_front: [176]              # the coarsest a/b = 2 mesh with a 4-ring band: SIF error <= 0.6 % for k2a <= 3 (docs/performance.md)
friction: [null, 0.02, 0.3]
# q_n [Pa]; with tau = 1 Pa (the base case) g = k_tau q_n / tau = k_tau. tol 1e-6 (the case default is
# 1e-8): max|K|/K_st moves by <= 1.1e-7 relative on this sweep's mesh (6 tasks, k2a 0.2-5, both
# shapes; docs/performance.md, "The seed sweep"), 4 orders below its error bars, for a third fewer iterations.
contact: {normal_pressure: 1.0, tol: 1.0e-6}
output: ../results/seed_figs
