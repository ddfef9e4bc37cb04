"""Workspace I/O: finding and reading workspaces and models, building them with pycolmap, results and writes.

SPEC "Terms" (workspace, scored model), "JSON field names" and "Outputs" (atomic writes);
also the worker pools every batch uses. The bottom layer, with ``db/``.
"""
