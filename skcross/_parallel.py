"""How many workers a parallel run starts."""

import sys

__all__ = ["capped_n_jobs"]


def capped_n_jobs(n_jobs, n_tasks, *, command, tasks, local=True, more=False):
    """The workers to start for joblib's ``n_jobs`` (None: 1, -1: every core) and
    ``n_tasks`` pieces of work (``tasks``, plural: ``"videos"``; ``more``: only so
    many were looked at): at most the tasks and, for ``local`` workers (not a Dask
    cluster's), the cores; a line ``skcross <command>: ...`` on stderr says so when
    that is fewer than asked (``--n-jobs 48`` for 3 videos on 2 cores starts 2).
    The one rule of ``skcross compare`` and ``predict``."""
    from joblib import cpu_count  # lazy: joblib only for a parallel run

    if n_jobs is None:
        return 1
    if not local and n_jobs == -1:
        return -1  # every worker of the cluster: it schedules the work
    limits = {tasks: max(n_tasks, 1)}
    counted = {tasks: f"{max(n_tasks, 1)}{'+' if more else ''}"}
    if local:
        limits["cores"] = cpu_count()
        counted["cores"] = str(limits["cores"])
    wanted = limits["cores"] if n_jobs == -1 else n_jobs
    used = min(wanted, *limits.values())
    if used < wanted:
        why = ", ".join(f"{count} {name}" for name, count in counted.items())
        print(
            f"skcross {command}: --n-jobs {n_jobs}: starting {used} worker(s) ({why}).",
            file=sys.stderr,
        )
    return used
