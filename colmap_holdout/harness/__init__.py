"""The degradation harness: pruned (D1 sparsity) and match-shuffled (D2) copies of a COLMAP database.

SPEC "Degradation harness (copies only, never in place)".
"""
