"""Designs of experiments, runners and the crash-safe dataset store (issue 5; not built yet)."""
