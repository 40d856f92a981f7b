"""The paper's scripted agents as benchmarks: R, PGS, RS, BNPS and AMTDS/ESC.

``python -m baselines.benchmark`` runs them on a map and prints the paper's measures.
"""
