# Held-out conditions of the classifier's generalisation benchmark:
#   syncsbc evaluate MODEL --conditions scenarios/conditions/generalisation.yaml [--out table.csv]
# Each condition simulates fresh episodes (seeds never used for training data) of every known controller
# over the physics-only default scenario plus its overrides, and scores every window of every robot's stream
# from max(t_GT, min_start_s) on. Episodes that never meet the (8-robot) ground-truth bands are kept from
# min_start_s (unconverged: keep): the bands do not fit other arenas and swarm sizes (docs/metrics.md).
# The issue's targets: accuracy >= 0.95 on every condition, >= 0.97 on the paper arena.
defaults:
  seeds: [1000, 1001, 1002]
  duration_s: 150      # seconds simulated per episode
  min_start_s: 60      # seconds; nothing earlier is scored
  unconverged: keep
  stride: 150          # samples between scored windows (600-sample windows)
  target: 0.95
conditions:
  - name: paper arena 1.71 x 1.42 m
    target: 0.97
  - name: arena 1.4 x 1.2 m
    set: [arena.width_m=1.4, arena.height_m=1.2]
  - name: arena 2.2 x 1.8 m
    set: [arena.width_m=2.2, arena.height_m=1.8]
  - name: arena 2.6 x 2.0 m
    set: [arena.width_m=2.6, arena.height_m=2.0]
  - name: 5 robots
    robots: [5]
  - name: 12 robots (arena scaled)
    robots: [12]
    set: [arena.scale_with_robots=true]
  - name: 16 robots (arena scaled)
    robots: [16]
    set: [arena.scale_with_robots=true]
  - name: random placement
    set: ["robots.placement={kind: random}"]
  - name: 5x noise
    set: [sensor.noise_frac=0.05]
  - name: +-20% variants
    variants: 2
    variant_scale: 0.2
    variants_only: true
