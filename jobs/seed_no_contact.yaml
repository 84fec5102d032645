# The no-contact curves of the seed's Figs 3-6 in the default setting of cases/penny.yaml
# (mesh.element sqrt_quadratic, one mesh, n_front auto: 40-72 by the wavelength at each k2a):
# |K_II/K_st| at beta = 0 and |K_III/K_st| at beta = 90 deg against k2a, a/b = 1 and 2.
#   python -m bie_mpi.sweep list jobs/seed_no_contact.yaml --dry-run
#   python -m bie_mpi.sweep run jobs/seed_no_contact.yaml --jobs 1 --ranks 2
#   python -m bie_mpi.sweep merge jobs/seed_no_contact.yaml results/seed_no_contact.h5
base: ../cases/penny.yaml
vary:
  crack.b: [1.0, 0.5]
  load.k2a: {start: 0.0, stop: 6.0, step: 0.1}
friction: [null]
output: ../results/seed_no_contact
