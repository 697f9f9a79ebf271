"""Where the search's independent chains run: this process, the machine's cores, or a
cluster.

- ``DMPL_SYNTH_CLUSTER=tcp://host:port``: a running Dask scheduler (the optional
  ``cluster`` extra installs ``dask[distributed]``); its workers run the chains' slices.
- otherwise ``DMPL_SYNTH_WORKERS`` processes (default: every core; in a multiprocessing
  child such as the server's job worker, only when the variable is set), when the search
  is worth the start-up of the processes (``PARALLEL_WORK``);
- otherwise (one core, ``DMPL_SYNTH_WORKERS=1``, a daemonic process that may not have
  children, or a small search) the chains run one after the other here.

Every option gives the same policy: the chains' states travel with their slices.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any

CLUSTER_ENV = "DMPL_SYNTH_CLUSTER"
WORKERS_ENV = "DMPL_SYNTH_WORKERS"
PARALLEL_WORK = 200_000
"""Distinct paths x iterations x chains below which processes cost more than they save
(about 6 s of search here; starting a process and importing costs 1 to 2 s)."""


def workers() -> int:
    """The local worker count: ``DMPL_SYNTH_WORKERS``, else the usable cores."""
    raw = os.environ.get(WORKERS_ENV, "").strip()
    if raw:
        try:
            return max(1, int(raw))
        except ValueError:
            return 1
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


@contextmanager
def _cluster(address: str) -> Iterator[Executor]:
    try:
        from distributed import Client
    except ImportError as exc:
        from dmpl_core.errors import DmplError

        raise DmplError(f"{CLUSTER_ENV} is set but Dask is not installed "
                        "(install the 'cluster' extra)") from exc
    client = Client(address, timeout="10s")
    try:
        yield client.get_executor()
    finally:
        client.close()


@contextmanager
def _local(n: int) -> Iterator[Executor]:
    # spawn, not fork: the caller may be a server process with threads
    pool = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"))
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def executor(chains: int, work: int = PARALLEL_WORK) -> Any:
    """A context manager giving an ``Executor`` for ``chains`` chains of ``work``
    (distinct paths x iterations x chains), or None to run them here."""
    address = os.environ.get(CLUSTER_ENV, "").strip()
    if address:
        return _cluster(address)
    # In a process that is itself a multiprocessing child (the server's job worker) cores
    # are used only when DMPL_SYNTH_WORKERS says so: the server sizes its own pool, and
    # a pool of a pool is not what an operator expects by default.
    if multiprocessing.parent_process() is not None and not os.environ.get(WORKERS_ENV):
        return None
    n = min(chains, workers())
    if n <= 1 or work < PARALLEL_WORK or multiprocessing.current_process().daemon:
        return None
    return _local(n)
