"""Curve features: evolute, involute, offset, PH curves, the LCG, geometry queries."""
