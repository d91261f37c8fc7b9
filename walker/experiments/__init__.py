"""Experiments: scenarios (TOML), walking and push runs, metrics, figures."""
