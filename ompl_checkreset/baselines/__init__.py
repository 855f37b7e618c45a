"""Baselines the check-and-reset loop is measured against."""
