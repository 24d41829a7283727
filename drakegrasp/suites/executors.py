"""Where a suite's runs run: local worker processes, a local Dask cluster, or a running Dask scheduler.

Each is an :class:`Executor` (``submit``, ``completed``, ``close``). The local pool's workers
are started with ``spawn`` (no state of the main process, no Drake in it) and end when the main
process ends, even when it is killed (``SIGKILL``): on Linux each asks the kernel for a signal
when its parent dies (``prctl(PR_SET_PDEATHSIG)``), elsewhere a thread of its own watches the
parent's process id; with the workers gone, multiprocessing's resource tracker ends too (it
ends when the last process holding its pipe has). A local Dask cluster's workers watch their
nanny the same way (Dask's own).

A scheduler address is checked before anything else is done with it (:func:`check_scheduler`,
``SCHEDULER_TIMEOUT`` in all): its form (``tcp://HOST:PORT`` or ``tls://HOST:PORT``), that
something answers there, that it answers as a Dask scheduler (its ``identity``) and that it has
workers, so that an unreachable, mistyped or foreign address is one error, at once, and a
suite never waits on a scheduler with no one to run it. Every task runs through :func:`on_worker`,
which returns the result with the host and process that made it (the timings and media say where
each run ran).
"""

from __future__ import annotations

import os
import signal
import socket
import sys
import threading
import time
from typing import Callable, Iterator, Optional

from drakegrasp.errors import InvalidParameterError, quoted

#: Most worker processes of a local pool or local Dask cluster (each holds a Drake plant or two,
#: about 0.5 GB; far more than any machine's cores would only thrash).
MAX_WORKERS = 64
#: Longest the check of a scheduler address may take, connection and answer together (s): well
#: inside the 10 s in which a bad input is refused.
SCHEDULER_TIMEOUT = 5.0
#: Schemes of a scheduler address that a suite connects to.
SCHEDULER_SCHEMES = ("tcp", "tls")
#: How often a worker without prctl looks whether its parent is still there (s).
PARENT_POLL_SECONDS = 1.0
#: Linux's prctl option that asks for a signal when the parent dies, and the signal (SIGKILL).
PR_SET_PDEATHSIG, SIGKILL = 1, 9


def on_worker(fn: Callable, arg) -> dict:
    """``fn(arg)`` with where it ran: ``{"result", "host", "pid"}``."""
    return {"result": fn(arg), "host": socket.gethostname(), "pid": os.getpid()}


def die_with_parent(parent: int) -> None:
    """A pool worker's initializer: end this process when the process ``parent`` ends; leave an
    interrupt (Ctrl-C, which the whole terminal's process group receives) to the parent, which
    ends the workers itself (:meth:`LocalPool.close` with ``abandon``)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, SIGKILL)
            if os.getppid() != parent:  # the parent died before the request was made
                os._exit(1)
            return
        except (OSError, AttributeError):
            pass

    def watch():
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="drakegrasp-parent-watch", daemon=True).start()


class Executor:
    """Submit work, take results as they come, close."""

    #: Whether the work runs in other processes than this one.
    name = "pool"

    def submit(self, fn: Callable, arg):
        raise NotImplementedError

    def completed(self, futures) -> Iterator:
        raise NotImplementedError

    def close(self, abandon: bool = False) -> None:
        """Release the workers: after the running tasks end, or at once with ``abandon``."""
        raise NotImplementedError


class LocalPool(Executor):
    """``workers`` spawned processes of this machine that end with this process."""

    def __init__(self, workers: int):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.name = f"{workers} local processes"
        self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                         initializer=die_with_parent, initargs=(os.getpid(),))

    def submit(self, fn, arg):
        return self._pool.submit(on_worker, fn, arg)

    def completed(self, futures):
        from concurrent.futures import as_completed

        return as_completed(futures)

    def close(self, abandon: bool = False) -> None:
        if abandon:  # interrupted: the runs under way are not waited for (a run may take a minute)
            for process in list((getattr(self._pool, "_processes", None) or {}).values()):
                process.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor(Executor):
    """A Dask client of a running scheduler, or of a local cluster it starts."""

    def __init__(self, client, cluster=None, name: str = "Dask"):
        self._client, self._cluster, self.name = client, cluster, name
        self._submitted: list = []

    def submit(self, fn, arg):
        future = self._client.submit(on_worker, fn, arg, pure=False)
        self._submitted.append(future)
        return future

    def completed(self, futures):
        from distributed import as_completed

        return as_completed(futures, loop=self._client.loop)

    def close(self, abandon: bool = False) -> None:
        if abandon:  # interrupted: the scheduler drops the runs not yet done
            self._client.cancel([f for f in self._submitted if not f.done()], force=True)
        self._submitted = []
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def check_scheduler(address, timeout: float = SCHEDULER_TIMEOUT) -> dict:
    """The identity of the Dask scheduler at ``address`` (with at least one worker), asked within
    ``timeout`` seconds in all; one error naming the address otherwise (module docstring)."""
    import asyncio

    if not isinstance(address, str) or "://" not in address:
        raise InvalidParameterError(f"--scheduler {quoted(address)} is not a scheduler address "
                                    f"(tcp://HOST:PORT)")
    scheme, _, location = address.partition("://")
    host, _, port = location.rpartition(":")
    if scheme not in SCHEDULER_SCHEMES or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise InvalidParameterError(f"--scheduler {quoted(address)} is not a scheduler address "
                                    f"({' or '.join(s + '://HOST:PORT' for s in SCHEDULER_SCHEMES)})")

    t = time.perf_counter()
    try:  # a plain connection first: a refused or unknown address is told at once (Dask retries)
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except OSError as error:
        reason = "no answer" if isinstance(error, TimeoutError) else (error.strerror or str(error))
        raise InvalidParameterError(f"--scheduler {quoted(address)}: no Dask scheduler answers there "
                                    f"({reason})") from None
    left = max(timeout - (time.perf_counter() - t), 0.1)

    async def ask():
        from distributed.comm import connect

        comm = await connect(address, timeout=left, handshake_overrides={})
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    async def bounded():
        return await asyncio.wait_for(ask(), left)

    try:
        answer = asyncio.run(bounded())
    except (asyncio.TimeoutError, TimeoutError):
        raise InvalidParameterError(f"--scheduler {quoted(address)}: what answers there did not answer as a Dask "
                                    f"scheduler within {timeout:g} s") from None
    except Exception:  # noqa: BLE001 - garbage where Dask's messages should be (a web server...)
        raise InvalidParameterError(f"--scheduler {quoted(address)}: what answers there does not speak Dask's "
                                    "protocol") from None
    if not isinstance(answer, dict) or answer.get("type") != "Scheduler":
        raise InvalidParameterError(f"--scheduler {quoted(address)}: what answers there is not a Dask scheduler")
    if not answer.get("workers"):
        raise InvalidParameterError(f"--scheduler {quoted(address)}: the scheduler has no workers to run the suite")
    answer["seconds"] = time.perf_counter() - t
    return answer


def make_executor(workers: Optional[int], scheduler: Optional[str], dask_local: bool) -> Executor:
    """The executor of the command line's choice: a scheduler (checked first), a local Dask
    cluster of ``workers``, or a local pool of ``workers`` (default: the cores)."""
    if workers is not None and not (isinstance(workers, int) and 1 <= workers <= MAX_WORKERS):
        raise InvalidParameterError(f"--workers must be from 1 to {MAX_WORKERS}, got {quoted(workers)}")
    workers = workers or min(os.cpu_count() or 1, MAX_WORKERS)
    if scheduler is not None:
        identity = check_scheduler(scheduler)
        from distributed import Client

        try:
            client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT}s", set_as_default=False)
        except (OSError, TimeoutError) as error:
            raise InvalidParameterError(f"--scheduler {quoted(scheduler)}: {error}") from None
        return DaskExecutor(client, name=f"the Dask scheduler at {scheduler} ({len(identity['workers'])} workers)")
    if dask_local:
        from distributed import Client, LocalCluster

        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        return DaskExecutor(Client(cluster, set_as_default=False), cluster, f"a local Dask cluster of {workers}")
    return LocalPool(workers)
