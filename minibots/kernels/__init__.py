"""Numba kernels: arrays and scalars in, arrays out; no Python objects in hot loops."""
