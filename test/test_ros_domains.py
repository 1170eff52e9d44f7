"""The domain allocator of the tests (test/support/ros_domains.py): ids outside every default,
Fast DDS ports that fit, and a lock per id that another process's lease really excludes."""
import subprocess
import sys
from pathlib import Path

import pytest

from support import ros_domains
from support import ros_domains as ros_domains_module
from support.ros_domains import acquire_domain, fast_dds_ports, usable_domain_ids

TEST_DIR = Path(__file__).resolve().parent


def test_ids_avoid_the_defaults_and_fit_the_port_formula():
    linux_default = usable_domain_ids(ephemeral=(32768, 60999))
    assert linux_default == [101, *range(215, 233)]
    for ids in (linux_default, usable_domain_ids(), usable_domain_ids(ephemeral=(1024, 65535))):
        assert ids and min(ids) > 100 and max(ids) <= 232, ids
        assert all(max(fast_dds_ports(d)) <= 65535 for d in ids)
    # domain 232, participant 32: the highest unicast user port of the formula
    assert max(fast_dds_ports(232)) == 7400 + 250 * 232 + 11 + 2 * 31 == 65473
    # the ephemeral range leaves nothing: the whole fitting range is used
    assert usable_domain_ids(ephemeral=(1024, 65535)) == list(range(101, 233))


@pytest.fixture
def lock_dir(tmp_path, monkeypatch):
    """A private lock directory; processes of other runs on the real domains are not seen."""
    monkeypatch.setattr(ros_domains, 'LOCK_DIR', tmp_path / 'locks')
    monkeypatch.setattr(ros_domains, 'SKIP_IDS_IN_USE', False)
    return tmp_path / 'locks'


def test_leases_are_exclusive_across_processes(lock_dir):
    ids = usable_domain_ids()
    code = (f'import sys; sys.path.insert(0, {str(TEST_DIR)!r}); '
            'from pathlib import Path; from support import ros_domains as r; '
            f'r.LOCK_DIR = Path({str(lock_dir)!r}); r.SKIP_IDS_IN_USE = False; '
            'lease = r.acquire_domain("other process"); print(lease.domain_id, flush=True); '
            'sys.stdin.read()')
    other = subprocess.Popen([sys.executable, '-c', code], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    try:
        held_elsewhere = int(other.stdout.readline())
        assert 'other process' in (lock_dir / f'{held_elsewhere}.lock').read_text()
        leases = [acquire_domain('this test', wait_s=0) for _ in range(len(ids) - 1)]
        got = [lease.domain_id for lease in leases]
        assert sorted(got + [held_elsewhere]) == ids          # every id once, none shared
        with pytest.raises(RuntimeError, match=r'(?s)every ROS domain id .* other process'):
            acquire_domain('one too many', wait_s=0)
        leases[0].release()
        again = acquire_domain('after a release', wait_s=0)
        assert again.domain_id == got[0]
        for lease in leases[1:] + [again]:
            lease.release()
    finally:
        other.stdin.close()
        other.wait(timeout=10)
    # the other process has ended: the kernel dropped its lock
    assert acquire_domain('after the other process', wait_s=0).domain_id in ids


def test_a_test_holds_its_domain(ros_domain, ros_env, ros_domains):
    assert ros_env['ROS_DOMAIN_ID'] == str(ros_domain)
    second = ros_domains()
    assert second != ros_domain
    with pytest.raises(RuntimeError):     # neither can be taken while this test holds them
        for _ in usable_domain_ids():
            acquire_domain('probe', exclude={d for d in usable_domain_ids()
                                             if d not in (ros_domain, second)}, wait_s=0)


def test_an_id_an_orphaned_process_still_uses_is_skipped(ros_domains, tmp_path, monkeypatch):
    """A process whose environment names a domain (an orphaned node holds no lock) keeps the
    allocator off that id while it lives; the id is given out again once it has gone. The two
    ids are held in the real lock directory for the test (no other run uses them), and offered
    from a private one."""
    ids = usable_domain_ids()
    used, spare = ros_domains(), ros_domains()
    monkeypatch.setattr(ros_domains_module, 'LOCK_DIR', tmp_path / 'locks')
    orphan = subprocess.Popen([sys.executable, '-c', 'import sys; sys.stdin.read()'],
                              stdin=subprocess.PIPE, env={'ROS_DOMAIN_ID': str(used)})
    try:
        assert orphan.pid in ros_domains_module.processes_on_domain(used)
        others = set(ids) - {used, spare}
        with acquire_domain('test', exclude=others, wait_s=0) as lease:
            assert lease.domain_id == spare
            with pytest.raises(RuntimeError, match='held'):
                acquire_domain('test', exclude=others, wait_s=0)
    finally:
        orphan.communicate(b'')
    assert orphan.pid not in ros_domains_module.processes_on_domain(used)
    with acquire_domain('test', exclude=set(ids) - {used}, wait_s=0) as lease:
        assert lease.domain_id == used
