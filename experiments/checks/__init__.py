"""Checks: the regression of every committed result, and the benchmark."""
