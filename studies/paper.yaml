# The reference paper's setting (Zhang et al., Appl. Sci. 2025, 15, 3913), on the embedded tire model:
# its training data (100 conditions: pure slip ratio up to 25 %, pure slip angle up to 15°, rated
# load, pressure, speed and friction), its sensitivity inputs (slip ratio U(0, 10 %), slip angle
# U(0°, 8°), 5 Gauss nodes), its feature threshold (S_i >= 0.6), its RBF network (MATLAB newrb,
# MSE goal 1e-5), its 80/20 split and its three sensor models as baselines; then a short search over
# one sensor per position and type.  One departure: the spread is chosen by leave-one-out error
# ("auto") instead of the paper's 0.85, which on our [-1, 1]-scaled features gives ~60 % MRE (see the
# README's table); write `spread: 0.85` to run the paper's value literally.
name: paper
description: >-
  The paper's setting: pure-slip training data at the rated point, MDRM inputs slip ratio and slip
  angle, newrb RBF network (spread by leave-one-out); its three sensor models against a short NSGA-II search.
seed: 0
# Fx and Fy only, as the paper: its design holds the load at 4821 N, so there is no Fz to learn.
targets: [Fx, Fy]
data:
  source: model
  design: {name: paper, n: 100}
  n_samples: 512
  # The one nominal tire, every disturbance off: the paper's own setting, for comparison with its Table 5.
  tires: nominal
sensitivity:
  inputs:
    slip_ratio: {distribution: uniform, low: 0.0, high: 0.10}
    slip_angle_deg: {distribution: uniform, low: 0.0, high: 8.0}
  n_nodes: 5
  threshold: 0.6
  driving_inputs: {Fx: [slip_ratio], Fy: [slip_angle_deg]}
estimator: {method: newrb, spread: auto, goal: 1.0e-5}
evaluation: {validation_fraction: 0.2, split: kfold, n_folds: 5}
space:
  max_count: 1
search:
  sampler: local
  n_trials: 150
robustness: {variants: 8}
baselines:
  paper_model_1: {sidewall_r: [A1, A3]}
  paper_model_2: {sidewall_l: [U3], sidewall_r: [A1, A3]}
  paper_model_3: {sidewall_l: [U3], crown: [U2], sidewall_r: [A1, A3]}
