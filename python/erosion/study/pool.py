"""Where a study's cases run when not one after the other: in spawned worker processes
(:func:`run_pool`, with the re-running of a case whose process died) or on a Dask cluster
(:func:`run_dask`, :func:`check_scheduler`). Both take the function that runs one case
(erosion.study.worker.run_one) and hand each result to ``collect``."""

from __future__ import annotations

import sys

from .expand import SweepError


#: a case whose worker dies (killed, out of memory, a lost Dask worker) is run this many times
#: more before its row says failed; in a process pool, counted in processes of its own only
#: (docs/sweep.md)
RETRIES = 1


def run_pool(run, todo, args, collect, workers):
    """The cases in spawned worker processes, at most ``workers`` at a time, each as
    ``run(*its args)``.

    A worker that dies breaks a concurrent.futures pool, and every case in flight in it
    has then lost its process, whichever of them killed it: each of them is run again alone,
    in a pool of its own, where a death is its own, and is a failed row (naming the exit: its
    signal or status) once its own process has died RETRIES + 1 times. A loss in the shared
    pool is not counted against a case, so a case beside one that kills its worker is never
    failed for it. The cases not yet started go on in a new shared pool."""
    items, lost = list(zip(todo, args)), []
    while items:  # a new pool after each break
        items, broken = _pool_round(run, items, collect, workers, alone=False)
        lost += broken
    for attempt in range(RETRIES + 1):
        for sc, _, why in lost:
            print(f"sweep: {sc.label}: its worker process {why}; it runs again in a process of its own",
                  file=sys.stderr)
        items, lost = [(sc, a) for sc, a, _ in lost], []
        while items:
            items, broken = _pool_round(run, items, collect, workers, alone=True)
            lost += broken
    for sc, _, why in lost:
        collect(sc, {"status": "failed", "error": f"worker lost {RETRIES + 1} times in a process of its own: its "
                                                  f"process {why} (killed, or out of memory); run the same command "
                                                  "again to retry it"})


def _pool_round(run, items, collect, workers, alone):
    """Run (case, args) items in spawned processes, at most ``workers`` at a time: in one
    shared pool, or (alone) each in a pool of one process. Returns the items not started
    (the shared pool broke) and the (case, args, how its process ended) of the cases lost."""
    import concurrent.futures as cf
    import multiprocessing as mp
    from concurrent.futures.process import BrokenProcessPool

    def new_pool(n):  # spawn: a forked child of a process that already ran OpenMP may hang
        return cf.ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn"))

    shared = None if alone else new_pool(workers)
    flight, pools, lost, broken = {}, ([] if alone else [shared]), [], False
    try:
        while flight or (items and not broken):
            while items and not broken and len(flight) < workers:
                sc, a = items.pop(0)
                ex = shared or new_pool(1)
                if alone:
                    pools.append(ex)
                try:
                    f = ex.submit(run, *a)
                except BrokenProcessPool:  # broke before one of its futures said so
                    items.insert(0, (sc, a))
                    broken = True
                    break
                flight[f] = (sc, a, ex, list((getattr(ex, "_processes", None) or {}).values()))
            if not flight:
                break
            done, _ = cf.wait(flight, return_when=cf.FIRST_COMPLETED)
            for f in done:
                sc, a, ex, procs = flight.pop(f)
                try:
                    s = f.result()
                except BrokenProcessPool:  # the process died: the case is lost, not failed
                    broken = not alone
                    lost.append((sc, a, _process_end(procs)))
                    continue
                except Exception as exc:  # noqa: BLE001 - a case's failure is data
                    s = {"status": "failed", "error": f"worker: {type(exc).__name__}: {exc}"}
                finally:
                    if alone:
                        ex.shutdown(wait=False)
                collect(sc, s)
    except BaseException:
        # Ctrl-C / SIGTERM (or the study's own table cannot be written): drop the queued cases;
        # the running ones get SIGTERM, write their checkpoint and stop (the next run resumes them)
        for ex in pools:
            for p in list((getattr(ex, "_processes", None) or {}).values()):
                if p.is_alive():
                    p.terminate()
            ex.shutdown(wait=True, cancel_futures=True)
        raise
    for ex in pools:
        ex.shutdown(wait=True)
    return items, lost


def _process_end(procs) -> str:
    """How the worker processes of a broken pool ended, in words."""
    import signal as _signal

    codes = []
    for p in procs:
        p.join(timeout=5)
        if p.exitcode:
            codes.append(p.exitcode)
    # the pool ends its other workers with SIGTERM: the one that died first ended otherwise
    codes.sort(key=lambda c: c == -_signal.SIGTERM)
    if not codes:
        return "died"
    if codes[0] > 0:
        return f"ended with exit status {codes[0]}"
    try:
        return f"was killed by signal {-codes[0]} ({_signal.Signals(-codes[0]).name})"
    except ValueError:
        return f"was killed by signal {-codes[0]}"


def check_scheduler(address: str) -> None:
    """--scheduler: 'local', 'local:N' or tcp://HOST:PORT (also tls://, ws://, wss://, or HOST:PORT),
    and a scheduler that answers there; checked before the study writes anything."""
    import importlib.util
    import socket
    from urllib.parse import urlsplit

    allowed = "allowed: local, local:N (N >= 1 workers), tcp://HOST:PORT, tls://HOST:PORT, HOST:PORT"
    if importlib.util.find_spec("distributed") is None:
        raise SweepError("--scheduler needs dask[distributed]: pip install 'erosion[sweep]'")
    if address == "local":
        return
    if address.startswith("local:"):
        n = address.split(":", 1)[1]
        if not n.isdigit() or int(n) < 1:
            raise SweepError(f"--scheduler {address!r}: N of local:N must be a whole number >= 1; {allowed}")
        return
    url = urlsplit(address if "://" in address else "tcp://" + address)
    try:
        port = url.port
    except ValueError:
        port = None
    if url.scheme not in ("tcp", "tls", "ws", "wss") or not url.hostname or port is None or url.path not in ("", "/"):
        raise SweepError(f"--scheduler {address!r}: not a scheduler address; {allowed}")
    try:
        socket.create_connection((url.hostname, port), timeout=5).close()
    except OSError as exc:
        raise SweepError(f"--scheduler {address!r}: no scheduler answers at {url.hostname}:{port} "
                         f"({exc.strerror or exc})") from None


def run_dask(run, scheduler, todo, args, collect, workers):
    """The cases on a Dask cluster: 'local' or 'local:N' (one started here) or a scheduler's
    address; a case whose worker died RETRIES + 1 times is a failed row."""
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepError("--scheduler needs dask[distributed]: pip install 'erosion[sweep]'") from None
    cluster = None
    if scheduler == "local" or scheduler.startswith("local:"):
        import dask

        n = int(scheduler.split(":", 1)[1]) if ":" in scheduler else workers
        # a task whose worker dies is run RETRIES times more, then fails (KilledWorker); one task
        # at a time on each worker, so that a worker's death counts against the case it ran only
        with dask.config.set({"distributed.scheduler.allowed-failures": RETRIES,
                              "distributed.scheduler.worker-saturation": 1.0}):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=30)
        except (OSError, TimeoutError) as exc:
            raise SweepError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    try:
        futs = {client.submit(run, *a, pure=False, key=f"erosion-{sc.label}-{sc.digest}"): sc
                for sc, a in zip(todo, args)}
        for f in as_completed(list(futs)):
            sc = futs[f]
            try:
                s = f.result()
            except Exception as exc:
                lost = type(exc).__name__ == "KilledWorker"  # every worker that ran it died
                s = {"status": "failed", "error": ("dask: worker lost: its process died (killed, or out of memory) "
                                                   "each time the case ran; run the same command again to retry "
                                                   "it. " if lost else "dask: ") + f"{type(exc).__name__}: {exc}"}
            collect(sc, s)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

