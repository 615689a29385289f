"""Experiments beyond the paper: questions its text leaves open, one module each."""
