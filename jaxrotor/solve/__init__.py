"""One solve layer for every analysis: the dynamic stiffness, its solvers, batching, status.

* ``stiffness``: ``D = K - w^2 M + i w (C + G)`` formed in one function, and its entrywise
  bound (the data whose rounding limits a solve's accuracy).
* ``solvers``: ``Dense``, ``BlockTridiagonal``, ``Auto`` (factorise once with ``init``, solve
  many with ``apply`` / ``transpose_apply``) and ``linear_solve`` -> ``Solution`` (value,
  status, the one error estimate; differentiable by implicit differentiation).
* ``blocktri``: the block-tridiagonal storage and its block LU kernels.
* ``speed``: the solves of one speed, of a batch and of a grid (``sweep``), with the dense redo
  of failed block solves, and the grid driver of the response entry points (``grid_sweep``).
* ``grid``: grid checks, padding to compiled sizes, batches, probe normalisation.
* ``status``: the status codes computed in the traced code, and the host-side raise.
* ``host``: ``Dense`` on the host (numpy and LAPACK), for the analyses that run outside XLA.
"""

from __future__ import annotations

from . import blocktri as blocktri
from . import grid as grid
from . import status as status
from .grid import bucket_batch as bucket_batch
from .grid import check_grid as check_grid
from .grid import equal_batches as equal_batches
from .grid import grid_bucket as grid_bucket
from .grid import map_batches as map_batches
from .grid import probe_keys as probe_keys
from .host import HostDense as HostDense
from .host import linear_solve_host as linear_solve_host
from .solvers import AUTO_MIN_GAIN as AUTO_MIN_GAIN
from .solvers import BLOCK_BACKWARD_TOL as BLOCK_BACKWARD_TOL
from .solvers import Auto as Auto
from .solvers import BlockTridiagonal as BlockTridiagonal
from .solvers import Dense as Dense
from .solvers import Solution as Solution
from .solvers import linear_solve as linear_solve
from .speed import SOLVERS as SOLVERS
from .speed import GridSweep as GridSweep
from .speed import Harmonics as Harmonics
from .speed import SpeedSolution as SpeedSolution
from .speed import choose_solver as choose_solver
from .speed import default_batch_size as default_batch_size
from .speed import grid_sweep as grid_sweep
from .speed import lateral_mask as lateral_mask
from .speed import redo_dense as redo_dense
from .speed import solve_at_speed as solve_at_speed
from .speed import solve_batch as solve_batch
from .speed import solver_batch_size as solver_batch_size
from .speed import solver_object as solver_object
from .speed import sweep as sweep
from .speed import sweep_jit as sweep_jit
from .speed import working_bytes_per_speed as working_bytes_per_speed
from .status import SingularResponseError as SingularResponseError
from .stiffness import dynamic_stiffness as dynamic_stiffness
from .stiffness import stiffness_bound as stiffness_bound
