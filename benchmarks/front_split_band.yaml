# The front ring split over the band where the one-ring bars exceed 0.5 % (docs/performance.md, "The front ring
# split"): both shapes, k2a 2.5-6 step 0.5, kτ 0.02 and 0.3 with the error estimate, on n_front 64 with the front
# ring split in two (the one-ring 72's points), the seed sweep's contact setting (jobs/seed_figs_errors.yaml).
#   python -m bie_mpi.sweep run benchmarks/front_split_band.yaml --jobs 2 --ranks 1      (10:18 on this machine)
#   python -m bie_mpi.sweep merge benchmarks/front_split_band.yaml results/front_split_band.h5
#   python postprocess/error_bars.py results/front_split_band.h5
#   python postprocess/compare_sweeps.py results/seed_figs_errors.h5 results/front_split_band.h5
base: ../cases/penny.yaml
vary:
  crack.b: [1.0, 0.5]
  load.k2a: {start: 2.5, stop: 6.0, step: 0.5}
  mesh.n_front: [64]
  mesh.band_rings: [2]
  mesh.front_ratio: [0.5]
  mesh.interior_ratio: [1.0]
friction: [0.02, 0.3]
contact: {normal_pressure: 1.0, tol: 3.0e-5, error_estimate: refine}
output: ../results/front_split_band
