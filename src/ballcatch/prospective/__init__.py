"""Prospective control: the SPEC §9 free-point scenarios, the gain sweep, its Ray engine, figures.

The law itself lives in :mod:`ballcatch.strategies.prospective`.
"""
