"""Absolute accuracy: GNSS/RTK positions, similarity fits, ground-truth models and surveyed GCPs.

SPEC "Absolute accuracy (`align`)" and "Survey-grade accuracy (`align`, `check`)".
"""
