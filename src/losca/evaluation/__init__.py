"""Evaluation: encounter models, campaigns, metrics, law comparisons."""
