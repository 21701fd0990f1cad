"""Baseline controllers (issue 8), same interface as DeepJacobianController."""
