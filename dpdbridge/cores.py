"""Sharing the machine's cores among the dpdbridge runs on it.

numba's OpenMP threads spin-wait between parallel regions: fastest for one run alone, and
several times the CPU when two multi-threaded runs share too few cores.  So a run whose
thread count is not fixed (``run.threads = 0``) takes its share of the cores it may use,
counting the other dpdbridge runs on the machine, and looks again every few seconds: two
such runs on two cores take one thread each, and the one left alone goes back to two.
A run is bit for bit the same on any number of threads, so a change of count mid-run
changes no result.

Each run holds an exclusive ``flock`` on a small file in a shared folder
(``$DPDBRIDGE_JOBS_DIR``, by default ``dpdbridge-jobs`` in the system's temporary folder),
whose text is the number of threads it asked for (0: a share).  The lock goes with the
process, however it ends, so a file that can be locked belongs to no live run and is
cleared.  Where the folder cannot be made or written, a run uses all its cores, as
without the sharing.
"""

import fcntl
import os
import tempfile
import time

__all__ = ["CoreShare", "cores_available", "jobs_dir", "machine_cores"]


def jobs_dir():
    return os.environ.get("DPDBRIDGE_JOBS_DIR") or os.path.join(tempfile.gettempdir(), "dpdbridge-jobs")


def machine_cores():
    """The cores this process may run on (its affinity where the system tells it)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def cores_available():
    """machine_cores(), capped by numba's thread pool."""
    import numba  # here, not at the top: machine_cores() serves commands that start without numba
    return max(1, min(machine_cores(), numba.config.NUMBA_NUM_THREADS))


def _set_threads(n):
    import numba
    numba.set_num_threads(n)


def _pool():
    import numba
    return numba.config.NUMBA_NUM_THREADS


class CoreShare:
    """This run's place among the dpdbridge runs on the machine.

    requested: the thread count asked for (0: a share of the cores).  threads: the count
    in use now.  poll() looks at the other runs at most every `interval` seconds and sets
    numba's thread count when the share changed; it returns the new count, or None.
    """

    def __init__(self, requested, interval=2.0, directory=None):
        self.requested = int(requested)
        self.interval = interval
        self.cores = cores_available()
        self.directory = directory or jobs_dir()
        self._file = None
        self._path = None
        self.others = 0
        # a run whose pool numba caps below the machine's cores (a sweep's worker) takes
        # no share: it counts as a fixed demand
        demand = self.requested
        if demand == 0 and self.cores < machine_cores():
            demand = self.cores
        self._register(demand)
        self.threads = self._share()
        _set_threads(self.threads)
        self._last = time.monotonic()

    def _register(self, demand):
        try:
            os.makedirs(self.directory, exist_ok=True)
            try:
                os.chmod(self.directory, 0o1777)  # shared by every user, like /tmp
            except OSError:
                pass
            # written under a temporary name, locked, then renamed: a reader never sees a
            # listed file that is not yet locked
            fd, tmp = tempfile.mkstemp(prefix=".new-", dir=self.directory)
        except OSError:
            return
        f = os.fdopen(fd, "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            f.write(f"{demand}\n")
            f.flush()
            os.chmod(tmp, 0o644)
            path = os.path.join(self.directory, f"{os.getpid()}-{os.path.basename(tmp)[5:]}.job")
            os.rename(tmp, path)
            self._file, self._path = f, path
        except OSError:  # no share: leave nothing behind
            f.close()
            try:
                os.unlink(tmp)
            except OSError:
                pass

    def _others(self):
        """The demands (threads asked for, 0: a share) of the other live runs."""
        demands = []
        try:
            names = os.listdir(self.directory)
        except OSError:
            return demands
        for name in names:
            path = os.path.join(self.directory, name)
            if not name.endswith(".job") or path == self._path:
                continue
            try:
                with open(path) as f:
                    try:
                        fcntl.flock(f, fcntl.LOCK_SH | fcntl.LOCK_NB)
                    except BlockingIOError:  # held: a live run
                        text = f.read().strip()
                        demands.append(int(text) if text.isdigit() else 0)
                        continue
                    fcntl.flock(f, fcntl.LOCK_UN)
                try:
                    os.unlink(path)  # nobody holds it: its run has ended
                except OSError:
                    pass
            except OSError:
                continue
        return demands

    def _share(self):
        if self.requested > 0:
            return min(self.requested, _pool())
        if self._path is None:
            return self.cores
        others = self._others()
        self.others = len(others)
        fixed = sum(d for d in others if d > 0)
        sharing = 1 + sum(1 for d in others if d == 0)
        return max(1, min(self.cores, (self.cores - fixed) // sharing))

    def poll(self):
        if self.requested > 0 or self._path is None:
            return None
        now = time.monotonic()
        if now - self._last < self.interval:
            return None
        self._last = now
        n = self._share()
        if n == self.threads:
            return None
        self.threads = n
        _set_threads(n)
        return n

    def close(self):
        if self._file is not None:
            try:
                os.unlink(self._path)
            except OSError:
                pass
            self._file.close()
            self._file = self._path = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
