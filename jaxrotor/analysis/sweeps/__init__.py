r"""Large unbalance-response sweeps: chunked grids, Monte Carlo unbalance sets, several devices.

``jaxrotor.unbalance_response`` solves a whole speed grid in one compiled call. Its memory is the
result, ``speeds x harmonics x n_dof`` complex amplitudes (16 bytes each), plus a working set of
``batch x (32 n_h + 64) n_dof^2`` bytes (``harmonic.default_batch_size``). Use this module when
that is too much for one call, when many unbalance sets run on the same rotor, or when several
devices should share the work:

* ``chunked_unbalance_response``: the grid in chunks of ``chunk`` speeds. Every chunk goes through
  the same compiled sweep (the last one is padded to the full chunk size with copies of the last
  speed, so nothing recompiles, and the padding is dropped). The results are filled into host
  (numpy) arrays, so a device holds one chunk at a time.
  A ``progress(done, total)`` callback is called after every chunk; ``text_progress()`` makes a
  text progress bar.
* ``monte_carlo_unbalance_response``: many unbalance sets (magnitudes and angles) at fixed
  locations. The response is linear in each unbalance's complex coefficient
  ``c_j = m_j e^{i sigma_j phi_j}`` (``sigma_j``: spin sign of its shaft; see
  ``jaxrotor.analysis.harmonic``), so for sample ``s`` and harmonic ``k``::

      Z_k(Omega; s) = sum_{j on shaft k} c_sj Z_j(Omega),

  where ``Z_j`` is the response to a unit unbalance (1 kg m at angle 0) at location ``j``. The
  sweep therefore factorises each ``D(Omega, w_k)`` once and solves it for one right-hand side
  per location (``vmap`` over the locations batches only the triangular solves: the assembly and
  the LU factors do not depend on the force), and the samples are one ``einsum``. The cost is
  one sweep plus a few triangular solves, not one sweep per sample.
* ``monte_carlo``: Monte Carlo over uncertain PARAMETERS (any pytree of samples: bearing
  coefficients, mesh stiffness, disk masses, unbalances; ``build(sample) -> (system,
  unbalances)``): every sample is a full sweep, streamed in chunks through one compiled program;
  returns the statistics of the maximum orbit radius per probe and speed (mean, percentiles,
  the probability of exceeding a vibration limit), not every sample's response
  (``uncertainty`` module docstring).
* ``sharded_unbalance_response`` and ``mesh=`` of the two functions above: the speed grid is split
  over the devices of a 1-D ``jax.sharding.Mesh`` whose axis is called ``"speeds"``
  (``speed_mesh()``), ``NamedSharding(mesh, PartitionSpec("speeds"))``; every device runs the
  same compiled sweep on its part of the grid (``jax.shard_map``), so the results equal the
  single-device sweep. Monte Carlo sample batches are split over the same mesh axis.

These are host-side drivers for concrete speed grids. ``chunked_unbalance_response`` also works
under ``jax.grad`` with respect to the system and the unbalances (the chunks are then kept as JAX
arrays and concatenated; tested against central differences). With ``jax.distributed`` (one
process per host or GPU) the same calls run over the devices of every process; results come back
gathered onto every process (``multihost_utils.process_allgather``), except the still-sharded
arrays that ``sharded_unbalance_response`` returns.

Submodules: ``chunked`` (``chunked_unbalance_response``), ``sharded``
(``sharded_unbalance_response`` and the one-call sweep of every driver), ``monte_carlo``
(``monte_carlo_unbalance_response``, ``MonteCarloResponse``), ``uncertainty`` (``monte_carlo``,
``MonteCarloStatistics``, ``scale_leaves``), ``devices`` (``speed_mesh``, the
mesh axis, gathering onto the host), ``layout`` (chunks and batches of a grid), ``progress``
(``text_progress``).
"""

from __future__ import annotations

from .chunked import chunked_unbalance_response as chunked_unbalance_response
from .devices import AXIS as AXIS
from .devices import speed_mesh as speed_mesh
from .monte_carlo import MonteCarloResponse as MonteCarloResponse
from .monte_carlo import monte_carlo_unbalance_response as monte_carlo_unbalance_response
from .progress import ProgressCallback as ProgressCallback
from .progress import text_progress as text_progress
from .sharded import sharded_unbalance_response as sharded_unbalance_response
from .uncertainty import MonteCarloStatistics as MonteCarloStatistics
from .uncertainty import monte_carlo as monte_carlo
from .uncertainty import scale_leaves as scale_leaves
