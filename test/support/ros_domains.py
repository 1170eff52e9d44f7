"""ROS domain ids for tests: each id is held by an exclusive lock for as long as a test uses it,
so no two tests, no two concurrent pytest runs (of any clone on this machine) and no test and a
user's graph share a domain.

The range: 101..232, minus the ids whose Fast DDS ports fall into this machine's ephemeral port
range.

- 0 is the ROS default (a user's graph), 1..100 is what hashing allocators use (ROS's own
  ``domain_coordinator`` for launch_testing, and this project's tests before): neither is used.
- Fast DDS ports (RTPS v2.x defaults, PB=7400, DG=250, PG=2; d0=0, d1=10, d2=1, d3=11):
  multicast discovery PB + DG*D + d0, multicast user PB + DG*D + d2, unicast discovery
  PB + DG*D + d1 + PG*p, unicast user PB + DG*D + d3 + PG*p, for participant id p (one per
  process on the domain and machine). UDP ports end at 65535, so D = 232 is the highest id that
  still has room for p up to 62: with MAX_PARTICIPANTS = 32 every id up to 232 fits.
- A port in the ephemeral range (Linux: /proc/sys/net/ipv4/ip_local_port_range, default 32768
  ..60999) may be held by any outgoing socket of the machine; Fast DDS then moves the participant
  to another id, which localhost discovery may not probe. So the ids whose ports touch that
  range are left out: with the Linux default that leaves 101 and 215..232 (19 ids). If nothing
  is left (a machine with an unusual ephemeral range), the whole 101..232 is used.

An id whose domain a live process still uses (its environment says ``ROS_DOMAIN_ID=<id>``: a
node orphaned by a killed run) is skipped although its lock is free.

The lock: ``fcntl.flock(LOCK_EX | LOCK_NB)`` on ``<LOCK_DIR>/<id>.lock``. The kernel drops it
when the holder closes the file or dies, so a crashed run leaves nothing held. The lock file
says who holds it (pid, test, working directory), to read when all ids are busy. The file
descriptor is not inherited by children (Python opens files non-inheritable); the tests stop
their children, and destroy their in-process rclpy contexts (a context only shut down keeps its
DDS participant, with its nodes, alive on the domain), before they release the id.
"""
from __future__ import annotations

import fcntl
import os
import time
from pathlib import Path

FIRST_ID, LAST_ID = 101, 232
MAX_PARTICIPANTS = 32
PORT_BASE, DOMAIN_GAIN, PARTICIPANT_GAIN = 7400, 250, 2
OFFSETS_PER_DOMAIN = (0, 1)            # d0, d2: multicast discovery and user traffic
OFFSETS_PER_PARTICIPANT = (10, 11)     # d1, d3: unicast discovery and user traffic
LOCK_DIR = Path(os.environ.get('INSECT_HOVER_DOMAIN_LOCK_DIR', '/tmp/insect-hover-ros-domains'))
WAIT_FOR_FREE_ID_S = 900.0             # all ids held: wait (another run ends), then fail
SKIP_IDS_IN_USE = True                 # skip an id a live process without its lock uses


def fast_dds_ports(domain_id: int, participants: int = MAX_PARTICIPANTS) -> list[int]:
    base = PORT_BASE + DOMAIN_GAIN * domain_id
    return ([base + d for d in OFFSETS_PER_DOMAIN] +
            [base + d + PARTICIPANT_GAIN * p for p in range(participants)
             for d in OFFSETS_PER_PARTICIPANT])


def ephemeral_port_range(path: Path = Path('/proc/sys/net/ipv4/ip_local_port_range')
                         ) -> tuple[int, int] | None:
    try:
        low, high = (int(v) for v in path.read_text().split())
    except (OSError, ValueError):
        return None
    return low, high


def usable_domain_ids(ephemeral: tuple[int, int] | None = None) -> list[int]:
    """The ids of FIRST_ID..LAST_ID whose ports all fit in 16 bits and stay out of the
    ephemeral range (the whole range if that leaves none)."""
    ephemeral = ephemeral_port_range() if ephemeral is None else ephemeral
    fitting = [d for d in range(FIRST_ID, LAST_ID + 1) if max(fast_dds_ports(d)) <= 65535]
    if ephemeral is None:
        return fitting
    low, high = ephemeral
    clear = [d for d in fitting if all(not low <= port <= high for port in fast_dds_ports(d))]
    return clear or fitting


class DomainLease:
    """One held domain id; ``release()`` (or exit of the with-block) gives it back."""

    def __init__(self, domain_id: int, fd: int):
        self.domain_id = domain_id
        self._fd: int | None = fd

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> 'DomainLease':
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _lock_dir() -> Path:
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    try:                               # shared by every user of the machine, like /tmp itself
        os.chmod(LOCK_DIR, 0o1777)
    except PermissionError:
        pass
    return LOCK_DIR


def _try_lock(domain_id: int, owner: str) -> DomainLease | None:
    path = _lock_dir() / f'{domain_id}.lock'
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    os.ftruncate(fd, 0)
    os.write(fd, f'pid {os.getpid()} cwd {os.getcwd()} {owner}\n'.encode())
    return DomainLease(domain_id, fd)


def _last_taken(domain_id: int) -> float:
    try:
        return (LOCK_DIR / f'{domain_id}.lock').stat().st_mtime
    except OSError:
        return 0.0


def _holders(ids: list[int]) -> str:
    lines = []
    for domain_id in ids:
        try:
            lines.append(f'{domain_id}: {(LOCK_DIR / f"{domain_id}.lock").read_text().strip()}')
        except OSError:
            pass
    return '\n'.join(lines)


def processes_on_domain(domain_id: int, proc: Path = Path('/proc')) -> list[int]:
    """PIDs of live processes (readable by us) whose environment names this domain id: a node
    orphaned by an earlier run holds no lock but still talks on its domain, and one stray
    subscriber there changes what a test's publisher sees (a test on that domain lost its first
    /clock messages so). Empty where /proc is not there."""
    needle = f'ROS_DOMAIN_ID={domain_id}'.encode()
    pids = []
    for entry in proc.glob('[0-9]*'):
        try:
            variables = (entry / 'environ').read_bytes().split(b'\0')
        except OSError:
            continue
        if needle in variables and int(entry.name) != os.getpid():
            pids.append(int(entry.name))
    return pids


def acquire_domain(owner: str, exclude: set[int] = frozenset(),
                   wait_s: float = WAIT_FOR_FREE_ID_S) -> DomainLease:
    """Hold a free domain id (not in ``exclude``), the least recently taken first (the lock
    file's time), so that an id just given back rests while others are free; waits while every
    id is held."""
    ids = [d for d in usable_domain_ids() if d not in exclude]
    if not ids:
        raise RuntimeError('no ROS domain id left to allocate')
    ordered = sorted(ids, key=_last_taken)
    deadline = time.monotonic() + wait_s
    while True:
        for domain_id in ordered:
            lease = _try_lock(domain_id, owner)
            if lease is not None and SKIP_IDS_IN_USE and processes_on_domain(domain_id):
                lease.release()        # held by nobody, but used: an orphan is on it
                lease = None
            if lease is not None:
                return lease
        if time.monotonic() > deadline:
            raise RuntimeError(f'every ROS domain id of {ids[0]}..{ids[-1]} has been held (or used '
                               f'by a process without a lock) for {wait_s:.0f} s; holders '
                               f'({LOCK_DIR}):\n{_holders(ids)}')
        time.sleep(0.5)
