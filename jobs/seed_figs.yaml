# The seed's Figs 3-6: |K_II/K_st| at beta = 0 and |K_III/K_st| at beta = 90 deg against k2a,
# a/b = 1 and 2, curves: no contact, k_tau = 0.02 and 0.3 (q_n = 1, tau = 1: g/tau = k_tau).
# One task per (b, k2a): its three friction values share the assembled and factorised harmonics.
# The mesh is the base case's default (sqrt_quadratic, n_front auto): with friction values in a task, the
# contact band (the front ring split in two: schema.CONTACT_BAND) on the coarsest of 40-64 on which every
# harmonic is assembled, else 64 (from k2a = 0.9 on the penny), shared by the no-contact curve (within
# 0.09 % of the independent values for 0 <= k2a <= 6); with friction the error is
# mostly the edge closure of the harmonics the mesh cannot assemble (README, "The error of a friction result").
#   python -m bie_mpi.sweep list jobs/seed_figs.yaml --dry-run
#   python -m bie_mpi.sweep run jobs/seed_figs.yaml --jobs 2 --ranks 1      (or jobs/sweep.sbatch)
# Two one-rank workers, fed a task at a time: 4:21-4:55 on this 2-core machine (7:08 for one 2-rank worker at the fourth stop), the same numbers
# (README, "Parameter sweeps").
#   python -m bie_mpi.sweep merge jobs/seed_figs.yaml results/seed_figs.h5
#   python postprocess/figs3to6.py results/seed_figs.h5
base: ../cases/penny.yaml
vary:
  crack.b: [1.0, 0.5]
  load.k2a: {start: 0.0, stop: 6.0, step: 0.1}
friction: [null, 0.02, 0.3]
# q_n [Pa]; with tau = 1 Pa (the base case) g = k_tau q_n / tau = k_tau. tol 3e-5 (the case default is
# 1e-8): over the 488 friction results of this sweep max|K|/K_st is within 8.3e-5 relative of tol 1e-6
# (2.8 x tol; tol 1e-5: 1.5e-5), at most 6.7 % of the point's error bar at every k2a > 0, for 15 % fewer
# iterations than tol 1e-5 (docs/performance.md, "The seed sweep"); the error estimate counts it (app.estimate,
# LOOP_FACTOR x tol). contact.step is the case default (auto: 0.5 + k2a/2).
contact: {normal_pressure: 1.0, tol: 3.0e-5}
output: ../results/seed_figs
