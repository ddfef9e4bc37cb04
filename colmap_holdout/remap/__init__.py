"""v2, the BA-independent stability check: map the retained images alone and compare after a Sim3.

SPEC "v2: BA-independent stability (`remap`)"; also ``--repeat``, the run-to-run floor.
"""
