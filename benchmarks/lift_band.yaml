# contact.lift at the seed sweep's largest error bars (results/seed_figs_errors, version 3): the penny at
# k2a 5.6 and 5.8 (kτ 0.3, K_II: 3.68 and 2.63 %), 5.0 (K_III 1.11 %), the ellipse at 4.5 (K_III 1.30 %),
# with the estimate's bars (contact.error_estimate: refine), the sweep's settings otherwise. Against the same
# tasks of jobs/seed_figs_errors.yaml: postprocess/compare_sweeps.py.
#   python -m bie_mpi.sweep run benchmarks/lift_band.yaml --jobs 1 --ranks 2
base: ../cases/penny.yaml
vary:
  crack.b: [1.0, 0.5]
  load.k2a: [4.5, 5.0, 5.6, 5.8]
friction: [0.02, 0.3]
contact: {normal_pressure: 1.0, tol: 3.0e-5, error_estimate: refine, lift: 1}
output: ../results/lift_band
