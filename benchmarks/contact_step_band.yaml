# The projection loop's step γ (contact.step) on the contact band (the front ring split, n_front 64 from k2a 0.9):
# the seed sweep's friction values and tolerance at k2a 1, 3, 5 on both shapes, γ from 0.7 to 4 [μ/a per radian]
# (auto: 0.5 + k2a/2 = 1, 2, 3), to see whether the rule tuned on one ring still gives the fewest iterations
# (docs/performance.md, "The contact band, the default"). The iterations are in each task's log line.
#   python -m bie_mpi.sweep run benchmarks/contact_step_band.yaml --jobs 2 --ranks 1
base: ../cases/penny.yaml
vary:
  crack.b: [1.0, 0.5]
  load.k2a: [1.0, 3.0, 5.0]
  contact.step: [0.7, 1.0, 1.4, 2.0, 2.8, 4.0]
friction: [0.02, 0.3]
contact: {normal_pressure: 1.0, tol: 3.0e-5}
output: ../results/contact_step_band
