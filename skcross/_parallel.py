"""How many workers a parallel run starts: the one rule of ``skcross compare`` and
``predict``."""

import sys

__all__ = ["capped_n_jobs"]


def capped_n_jobs(n_jobs, n_tasks, *, command, tasks, local=True, more=False):
    """The workers to start for ``n_jobs``: at most the tasks there are and (for
    local workers) the cores; a line on stderr says so when that is fewer than
    asked (``--n-jobs 48`` for 3 videos on 2 cores starts 2). ``-1`` asks for
    every core; None is 1. The one rule of ``skcross compare`` and ``predict``.

    Parameters
    ----------
    n_jobs : int or None
        joblib's ``n_jobs``: a positive integer or -1.
    n_tasks : int
        How many independent pieces of work there are.
    command : str
        ``skcross <command>`` prefixes the line.
    tasks : str
        What the pieces are, plural (``"videos"``).
    local : bool, default=True
        Whether the workers are processes of this machine (not a Dask cluster's).
    more : bool, default=False
        There are more than ``n_tasks`` tasks (only so many were looked at).
    """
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
