"""The internal hold-out (v1): the seeded split, trusted points, PnP re-localisation, errors and mAA.

SPEC "Hold-out split" and "v1: track-leakage-free hold-out (`score`)". The split and the
metrics here are also what v2 and the accuracy checks reuse.
"""
