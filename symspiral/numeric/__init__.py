"""Numeric layer: arrays in, arrays out; never imports sympy."""
