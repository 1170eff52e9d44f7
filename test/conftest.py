"""Shared fixtures of the integration tests (test/).

``ros_domain``, ``ros_domains`` and ``ros_env`` (a held domain id and the environment of ROS runs
in it) come from the root conftest.py, shared with src/*/test/.

- ``ros_context``: a private, initialised ``rclpy.Context`` in that domain, shut down afterwards.
- ``child_process``: starts Python child processes (this interpreter, i.e. the venv's), reads
  their output in the background, waits for lines with a deadline, and stops them by PID at the
  end of the test (never by name).
- ``wait_until``: polls a predicate until it holds or a deadline passes.

The tests run with the venv's python (scripts/hover.sh test), so ``sys.executable`` and
``sys.prefix`` are the venv's.
"""
import time
from pathlib import Path

import pytest

# one child-process helper for all tests (the package tests in src/*/test use it too)
from support.processes import Child
from support.rclpy_context import close_context

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def ros_context(ros_env):
    """A private rclpy context in the test's domain."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    yield context
    close_context(context)


def wait_until_true(predicate, timeout_s: float, what: str, poll=None, interval_s: float = 0.02):
    """Call ``poll()`` (e.g. an executor's spin_once) until ``predicate()`` holds; fail the test
    with ``what`` if it does not within timeout_s."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f'timed out after {timeout_s} s waiting for {what}')
        if poll is not None:
            poll()
        else:
            time.sleep(interval_s)


@pytest.fixture
def wait_until():
    return wait_until_true


@pytest.fixture
def child_process(ros_env):
    """Factory: ``child_process(args...)`` starts ``python args...`` in the test's ROS
    environment (``env=`` and ``cwd=`` override); every child is stopped after the test."""
    children: list[Child] = []

    def start(*args, env=None, cwd=REPO) -> Child:
        child = Child(args, env=env or ros_env, cwd=cwd)
        children.append(child)
        return child

    yield start
    for child in children:
        child.stop()
