# The extended study: combined slip with varying load, pressure, speed and friction (a scrambled
# Sobol' design over placement.designs.EXTENDED_RANGES), six MDRM inputs, the study-default RBF network
# (ridge by leave-one-out), and a full NSGA-II search over every position, type, axis subset and up to two
# sensors per position.  The paper's three models are the baselines.
name: default
description: >-
  Extended design (braking and driving, both cornering directions, load 2500-7000 N, 0.20-0.28 MPa,
  30-120 km/h, friction 0.4-1.0); the full sensor space with up to two sensors per position.
seed: 0
# Fz too: the design varies the load (2500-7000 N) and nearly every channel's contact length shows it.
targets: [Fx, Fy, Fz]
data:
  source: model
  design: {name: extended, n: 256}
  n_samples: 512
  # Every condition on its own tire of the line (the defaults, written out): production scatter,
  # wear, temperature, inflation leak, the road's, tread's and sensor's disturbances, each curve
  # the mean of 8 revolutions.  The validation block's tires are tires the estimator never saw.
  tires:
    spread:
      radial_stiffness_N_per_m: {distribution: uniform, low: -0.05, high: 0.05}
      contact_length_m: {distribution: uniform, low: -0.05, high: 0.05}
      slip_stiffness_N: {distribution: uniform, low: -0.05, high: 0.05}
      cornering_stiffness_N_per_rad: {distribution: uniform, low: -0.05, high: 0.05}
      belt_bending_stiffness_Nm2: {distribution: uniform, low: -0.10, high: 0.10}
      sidewall_bulge_gain: {distribution: uniform, low: -0.10, high: 0.10}
      relaxation_length_m: {distribution: uniform, low: -0.10, high: 0.10}
    wear: [0, 1]
    temperature_C: [10, 60]
    leak: [-0.05, 0]
    tpms_error_kPa: 7
    disturbances: {pitch: true, road: true, scatter: true, mounting: true, gain: true, offset: true, thermal: true}
    n_revolutions: 8
sensitivity:
  # One-sided slip ranges like the paper's: MDRM is undefined for a feature whose mean is zero,
  # which a range symmetric about zero slip would give the shear-driven features.
  inputs:
    slip_ratio: {distribution: uniform, low: 0.0, high: 0.15}
    slip_angle_deg: {distribution: uniform, low: 0.0, high: 10.0}
    load_N: {distribution: uniform, low: 2500.0, high: 7000.0}
    pressure_MPa: {distribution: uniform, low: 0.20, high: 0.28}
    speed_kmh: {distribution: uniform, low: 30.0, high: 120.0}
    friction: {distribution: uniform, low: 0.4, high: 1.0}
  n_nodes: 5
  threshold: 0.6
  # With six inputs a feature's variance is shared; the force depends on slip, load and friction,
  # so a feature is selected by the share those three explain together.
  driving_inputs:
    Fx: [slip_ratio, load_N, friction]
    Fy: [slip_angle_deg, load_N, friction]
    # Deflection Fz/k_z(p) and contact length (2a ~ Fz^0.65 p^-0.45) respond to load and pressure
    # together; a contact-length feature splits its variance between the two.
    Fz: [load_N, pressure_MPa]
# estimator: the study default (placement.estimator.STUDY_DEFAULT): an exact RBF network,
# centres at every training sample, ridge chosen by leave-one-out error.
evaluation: {validation_fraction: 0.2, split: kfold, n_folds: 5}
space:
  max_count: 2
search:
  sampler: local
  n_trials: 600
# mre_transfer: eight draws of fresh validation tires from twice the training spread (a stress test).
robustness: {variants: 8}
baselines:
  paper_model_1: {sidewall_r: [A1, A3]}
  paper_model_2: {sidewall_l: [U3], sidewall_r: [A1, A3]}
  paper_model_3: {sidewall_l: [U3], crown: [U2], sidewall_r: [A1, A3]}
