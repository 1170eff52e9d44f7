"""Ending an in-process rclpy context completely.

``rclpy.try_shutdown(context=...)`` alone leaves the context's DDS participant, and the nodes it
carried, alive on the domain until the context object is destroyed (measured: a node destroyed
and its context shut down is still listed by another process). A later test that gets the same
domain id would then meet that participant, e.g. a reliable subscriber nobody reads any more,
which a lock-step publisher waits for. An executor made on the context keeps the participant
alive the same way: shut it down (``executor.shutdown()``) before the context (measured: without
it, the node is still listed after ``close_context``; with it, not)."""


def close_context(context) -> None:
    import rclpy
    rclpy.try_shutdown(context=context)
    destroy = getattr(context, 'destroy', None)
    if destroy is not None:
        destroy()


def spin_until(executor, predicate, timeout_s: float, what: str) -> None:
    """Spin ``executor`` until ``predicate()``; an assertion naming ``what`` after ``timeout_s``
    (a hang guard: the tests end on events, not on this time)."""
    import time
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f'timed out after {timeout_s} s waiting for {what}'
        executor.spin_once(timeout_sec=0.05)
