"""Fixtures of every test (test/ and src/*/test/; this file sits at pytest's rootdir).

- ``ros_domain``: a ROS domain id held for this test only (support.ros_domains: ids 101..232
  minus those whose Fast DDS ports touch the ephemeral port range, each held by a lock file, so
  concurrent tests and test runs on this machine never share one).
- ``ros_domains``: ``ros_domains()`` holds one more id for this test (a test that runs two graphs
  that must not meet).
- ``ros_env``: the environment for ROS runs of this test in ``ros_domain`` (also applied to
  os.environ, so in-process nodes and child processes meet): localhost-only discovery, Fast DDS,
  the venv on ``AMENT_PREFIX_PATH``, the sources on ``PYTHONPATH``.
"""
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / 'test'))

from support.processes import ros_env as _ros_env_for  # noqa: E402
from support.ros_domains import acquire_domain  # noqa: E402


@pytest.fixture
def ros_domains(request):
    leases = []

    def allocate() -> int:
        lease = acquire_domain(request.node.nodeid, exclude={le.domain_id for le in leases})
        leases.append(lease)
        return lease.domain_id

    yield allocate
    for lease in leases:
        lease.release()


@pytest.fixture
def ros_domain(ros_domains) -> int:
    return ros_domains()


@pytest.fixture
def ros_env(ros_domain, monkeypatch) -> dict:
    for key, value in _ros_env_for(ros_domain).items():
        if os.environ.get(key) != value:
            monkeypatch.setenv(key, value)
    return dict(os.environ)
