# Penny-shaped crack (a = b) whose faces are pressed together by a constant normal pressure q_n and
# interact by Coulomb friction (coefficient k_tau) under a normally incident, time-harmonic SV wave:
# the seed's Fig. 2 (stick/slip zones and normalised slip over the period). Lengths in m, stresses in Pa.
#
# Load: the incident wave loads the crack faces by the shear traction p*(t) = tau cos(wt) e1
# (sign and amplitude convention of the solver: p*(theta) = Re(e^{i theta}) e1, theta = wt, times tau).
# Friction: the faces stick while the contact traction |q_tau| < k_tau q_n and slip at |q_tau| = k_tau q_n.
# tau, q_n and k_tau enter only through g/tau = k_tau * q_n / tau (here 0.3 * 1.0 / 1.0 = 0.3):
# results normalised by tau (tractions), by the static centre slip (slip) and by the static SIFs depend
# on g/tau alone; tau = 1 Pa is a unit load amplitude (the absolute values in the file scale with tau).
material: {E: 200.0e+9, nu: 0.25, rho: 7800.0}
crack: {a: 1.0, b: 1.0}
load: {k2a: 1.0, tau: 1.0}        # k2a = shear wave number x a; tau = amplitude of p*(t) = tau cos(wt) e1 [Pa]
contact:
  friction: 0.3                   # k_tau, the Coulomb coefficient
  normal_pressure: 1.0            # q_n [Pa] pressing the faces together: g/tau = k_tau q_n / tau = 0.3
# The default family (Δu = w·φ, φ quadratic per element) on the contact band: 64 front elements, the front
# ring split in two rings of half its width (band_rings and front_ratio auto; schema.CONTACT_BAND). A harmonic
# is assembled down to 2 elements per shear wavelength (at k2a = 1: k = 1 … 27), the rest take the edge
# closure (the plane-wave impedance with the half-plane response near the front, README, "The error of a
# friction result").
# The first version's setting (piecewise constants, n_front 128): tests/cases/penny_friction_constant.yaml.
mesh: {element: sqrt_quadratic, n_front: auto, band_rings: auto, front_grading: auto}
solver: {symmetry: quarter}
petsc_options: ""
output: {path: results/penny_friction.h5}
