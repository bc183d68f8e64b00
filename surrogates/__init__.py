"""Heuristic laws, CasADi export and plant models (issues 7 and 8; not built yet)."""
