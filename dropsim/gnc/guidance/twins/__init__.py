"""Compiled twins of the built-in guidance laws (numba, no fast-math).

A twin is written operation for operation as its Python law, with the law's parameters and
memory in flat float arrays, so that the compiled drop (:mod:`dropsim.drop_kernel`) flies a
drop with the same bits as the Python loop. The Python law stays the reference and what a
plug-in law is; the array layouts the twins share are in :mod:`.layout`.
"""
