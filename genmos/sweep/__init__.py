"""Parameter sweeps: ``genmos sweep SWEEP.yaml`` (a grid of missions or benchmark trials)."""
