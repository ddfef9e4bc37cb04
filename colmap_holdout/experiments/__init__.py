"""The paper's experiments: degradation and variant sweeps, competing proxies, statistics, graphs, figures.

SPEC "Degradation harness" and "Natural pipeline variants (`sweep --mode variants`)".
"""
