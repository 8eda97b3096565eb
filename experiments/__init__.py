"""Hydra experiment runners around the `nlgpc` library (the only code that knows both)."""
