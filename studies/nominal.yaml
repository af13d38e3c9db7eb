# studies/default.yaml on the one nominal 205/55 R16 tire (data.tires: nominal) and nothing else
# changed: the reference the tire line is compared with (README, "Training across the tire line").
# tests/test_repo.py keeps it equal to default.yaml in every other key.
name: nominal
description: >-
  The one nominal tire. Extended design (braking and driving, both cornering directions, load 2500-7000 N, 0.20-0.28 MPa,
  30-120 km/h, friction 0.4-1.0); the full sensor space with up to two sensors per position.
seed: 0
# Fz too: the design varies the load (2500-7000 N) and nearly every channel's contact length shows it.
targets: [Fx, Fy, Fz]
data:
  source: model
  design: {name: extended, n: 256}
  n_samples: 512
  # The one nominal tire, every disturbance off, one revolution per curve: the default study as it
  # was before it trained across the tire line (README: the tables measured on the nominal tire).
  tires: nominal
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
