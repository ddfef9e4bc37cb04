"""First in a local pool's preload list: the fork server dies with the process that started it.

Importing this module anywhere but in multiprocessing's fork server does nothing.
"""

from colmap_holdout.io.lifetime import arm_fork_server, imported_by_fork_server

if imported_by_fork_server():
    arm_fork_server()
