"""Tests for jaxrotor._background: the background job of report.analyse and its shared map."""

import threading
import time

import pytest

from jaxrotor import _background as bg


def test_shared_map_keeps_order_and_the_waiting_thread_helps():
    who = []

    def slow_square(x):
        who.append(threading.current_thread().name)
        time.sleep(0.05)  # long enough for the waiting thread (polling every 5 ms) to join in
        return x * x

    def job_body():
        return bg.shared_map(slow_square, range(20))

    job = bg.Job(job_body, name="worker")
    assert job.result() == [x * x for x in range(20)]
    assert len(who) == 20
    assert "worker" in who and threading.current_thread().name in who  # both threads took tasks


def test_shared_map_outside_a_job_is_a_loop():
    assert bg.shared_map(lambda x: x + 1, [1, 2, 3]) == [2, 3, 4]
    bg.check_cancelled()  # not in a job: nothing to cancel


def test_errors_reach_the_caller():
    def bad(x):
        if x == 3:
            raise ValueError("speed 3 is bad")
        return x

    job = bg.Job(lambda: bg.shared_map(bad, range(8)))
    with pytest.raises(ValueError, match="speed 3 is bad"):
        job.result()
    with pytest.raises(KeyError):
        bg.Job(lambda: {}["missing"]).result()


def test_cancel_stops_the_job_at_its_next_check():
    started, calls = threading.Event(), []

    def body():
        started.set()
        for _ in range(10_000):
            bg.check_cancelled()
            calls.append(1)
            time.sleep(0.001)
        return "finished"

    job = bg.Job(body)
    started.wait(5)
    job.cancel()
    assert len(calls) < 10_000
    with pytest.raises(bg.Cancelled):
        job.result()


def _spline_system(interpolation):
    import numpy as np

    import jaxrotor as jr

    sp = np.linspace(10.0, 500.0, 12)
    kxx = 1e7 + 1e4 * sp
    bearings = [
        jr.Bearing("rotor", n, speeds=sp, kxx=kxx, kyy=kxx, cxx=1e3 + sp, cyy=1e3 + sp,
                   interpolation=interpolation)
        for n in (0, 4)
    ]  # fmt: skip
    shaft = jr.Shaft("rotor", lengths=[0.2] * 4, outer_diameters=[0.05] * 4)
    return jr.System(shafts=[shaft], bearings=bearings)


def test_lapack_in_the_assembly_keeps_compiled_calls_apart(monkeypatch):
    """A spline table's moments are a LAPACK solve inside the assembly, a linear table has none
    (``assembly_uses_lapack`` reads the lowered program). Where there is one, the modal half's
    ``Host.matrices`` and the forced half of ``report.analyse`` take ``XLA_LOCK`` (two batched
    LAPACK kernels at once deadlocked XLA's 2-thread pool: ``jaxrotor._background``)."""
    from jaxrotor.analysis.modal import one_speed
    from jaxrotor.assembly import assembly_uses_lapack

    spline, linear = _spline_system("spline"), _spline_system("linear")
    assert assembly_uses_lapack(spline, "synchronous")
    assert not assembly_uses_lapack(linear, "synchronous")

    held = []

    class Recording:
        def __enter__(self):
            held.append(threading.current_thread().name)

        def __exit__(self, *exc):
            return False

    monkeypatch.setattr(one_speed, "XLA_LOCK", Recording())
    one_speed.Host(spline).matrices(20.0)
    assert held == [threading.current_thread().name]
