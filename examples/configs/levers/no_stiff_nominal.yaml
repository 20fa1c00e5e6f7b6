# Every mission-safety lever but the stiff four-rotor loop: the former attitude weights
# (Q on n: 100 instead of 1000; a per-lever ablation).
controller:
  nominal:
    Q: [100.0, 100.0, 4.0, 1.0, 1.0, 0.5]
