# Realism profile `panda` (`dteach synth dataset --realism panda`, scenario key `realism: panda`):
# what separates a real Panda's contact-torque estimate from the simulator's clean one
# (docs/simulator.md, "Realistic simulation", argues every number; compiled into libs/sim).
# Each run draws its own robot from these ranges, from substreams of the run's seed.
realism:
  name: panda
  model_error:
    # The simulated plant differs from the model the observer (and every dteach tool) uses.
    link_mass: 0.03       # each link's mass x (1 + u), u uniform in +-this [-]
    link_com: 0.05        # each link's centre of mass x (1 + u) [-]
    link_inertia: 0.2     # each link's inertia about its CoM x (1 + u) [-]
    payload_mass: [0, 0.1]   # an unmodelled load on the flange [kg]
    payload_com: [0, 0.1]    # its CoM along the flange z axis [m]
    friction_scale: [0.8, 1.2]  # plant friction = this x the model's, per joint [-]
  sensor:
    offset: [0.3, 0.9]    # |offset| of tau_ext at rest per joint, random sign [Nm]
    drift: 0.01           # largest |drift rate| of that offset per joint [Nm/s]
    encoder_resolution: 1.2e-5  # link encoder quantum of q [rad] (19 bit per turn)
    velocity_noise: 5e-4  # white noise on dq [rad/s]
  estimate:
    gain: 50              # momentum observer gain [1/s] (the estimator's default)
    filter_hz: 100        # first-order low-pass of the estimate [Hz] (libfranka's default cut-off)
