"""The delivery verdict: completeness, internal consistency and external accuracy, in batches and as HTML.

SPEC "Outputs" (exit codes, the caveat) over `check` and `report`; it composes the
hold-out and the accuracy checks.
"""
