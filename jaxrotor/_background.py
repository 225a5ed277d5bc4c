"""One background thread for host work that can run beside compiled code (``report.analyse``
runs the modal analyses there while the response sweeps run in the main thread).

Why a thread helps on a 2-core machine: the modal analyses are LAPACK eigen-solves that release
the GIL (``jaxrotor._geev``), and the main thread's sweeps run in XLA, which releases it too, so
the two proceed on separate cores. When the main thread has nothing left to do but wait for the
job (``Job.result``), it takes part of the job's remaining independent tasks (``shared_map``:
the speeds of a Campbell grid, of a critical-speed search step) instead of idling, so the two
threads finish together. At most two threads compute at any time (the job's and the one
waiting for it), each with single-threaded OpenBLAS (``OPENBLAS_NUM_THREADS=1``, set in
``jaxrotor/__init__.py``): a 2-core machine is not oversubscribed. The results do not depend
on the schedule: every task is a pure function of its input, and results keep their order.

Cancellation is cooperative: ``Job.cancel`` sets an event that ``check_cancelled`` (called by
the host eigen-solves before each solve) turns into ``Cancelled`` in the worker, so an error or
Ctrl-C in the main thread stops the worker within one eigen-solve.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Iterable
from typing import Any

_LOCAL = threading.local()

#: Held around a compiled call that may run beside another thread's compiled call
#: (``Host.matrices`` in the job, and in ``report.analyse`` the forced half where its
#: assembly calls LAPACK): XLA's CPU runtime runs both programs on its thread pool (as many
#: threads as cores), and a LAPACK kernel over a batch (``jaxlib``'s ``ParallelBatchMap``) waits
#: on its pool thread for batch work queued on the same pool; two such kernels at once on a
#: 2-core machine leave no thread to run that work and both wait for ever (seen with jaxlib
#: 0.10.2: ``jaxrotor run`` on a model with spline bearing tables hung in step 4). The host
#: eigen-solves (LAPACK through ctypes, outside XLA) still run beside compiled code.
XLA_LOCK = threading.Lock()


class Cancelled(Exception):
    """Raised in a background job whose result is no longer wanted."""


def check_cancelled() -> None:
    """Raise ``Cancelled`` if the calling thread is a cancelled ``Job``; no-op elsewhere."""
    event = getattr(_LOCAL, "cancel", None)
    if event is not None and event.is_set():
        raise Cancelled()


class _Batch:
    """The tasks of one ``shared_map`` call: results by index, the first error, a countdown."""

    def __init__(self, fn: Callable[[Any], Any], items: list):
        self.fn, self.items = fn, items
        self.out: list = [None] * len(items)
        self.error: BaseException | None = None
        self.left = len(items)
        self.done = threading.Condition()

    def run(self, i: int) -> None:
        try:
            if self.error is None:
                self.out[i] = self.fn(self.items[i])
        except Exception as err:  # handed to the thread that called shared_map
            self.error = self.error or err
        except BaseException:  # Ctrl-C in the helping thread: the batch fails, the interrupt
            self.error = self.error or Cancelled()  # goes on in this thread
            raise
        finally:
            with self.done:
                self.left -= 1
                if self.left == 0:
                    self.done.notify_all()


def shared_map(fn: Callable[[Any], Any], items: Iterable) -> list:
    """``[fn(x) for x in items]``. Inside a ``Job``, the thread waiting for the job's result may
    run some of the calls; elsewhere (or with one item) a plain loop."""
    items = list(items)
    tasks = getattr(_LOCAL, "tasks", None)
    if tasks is None or len(items) < 2:
        return [fn(x) for x in items]
    batch = _Batch(fn, items)
    for i in range(len(items)):
        tasks.put((batch, i))
    while True:  # the job's own thread takes tasks too, until the queue is empty
        try:
            b, i = tasks.get_nowait()
        except queue.Empty:
            break
        b.run(i)
    with batch.done:
        batch.done.wait_for(lambda: batch.left == 0)
    if batch.error is not None:
        raise batch.error
    return batch.out


class Job:
    """``fn(*args)`` in a daemon thread; ``result()`` joins it and returns (or re-raises)."""

    def __init__(self, fn: Callable[..., Any], *args: Any, name: str = "jaxrotor-job"):
        self._cancel = threading.Event()
        self._tasks: queue.SimpleQueue = queue.SimpleQueue()
        self._value: Any = None
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, args=(fn, args), name=name, daemon=True)
        self._thread.start()

    def _run(self, fn: Callable[..., Any], args: tuple) -> None:
        _LOCAL.cancel, _LOCAL.tasks = self._cancel, self._tasks
        try:
            self._value = fn(*args)
        except BaseException as err:  # handed to the thread that asks for the result
            self._error = err

    def result(self) -> Any:
        """Wait for the job, running its queued ``shared_map`` tasks meanwhile."""
        while self._thread.is_alive():
            try:
                batch, i = self._tasks.get(timeout=0.005)
            except queue.Empty:
                continue
            batch.run(i)
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._value

    def cancel(self) -> None:
        """Stop the job at its next ``check_cancelled`` and wait for it (its result is lost)."""
        self._cancel.set()
        self._thread.join()
