"""POD reduced-order bearing models and coefficient regressions (issue 6; not built yet)."""
