"""Refuse, before generating anything, synthetic data that cannot fit in memory."""

__all__ = ["check_memory"]

# peak memory per generated row, measured (make_crossing_poses: about 4.2 kB per
# pose, make_crossing_sequences about 3.3 kB per frame) and rounded up
BYTES_PER_ROW = 5_000


def _size(n_bytes):
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n_bytes < 1000 or unit == "PB":
            return f"{n_bytes:,.0f} {unit}" if unit == "B" else f"{n_bytes:,.1f} {unit}"
        n_bytes /= 1000


def check_memory(n_rows, what, hint="ask for fewer"):
    """Raise a ValueError when ``n_rows`` generated rows cannot fit in memory.

    ``what`` names the option that asked for them (``"--n 5000"``) and
    ``hint`` says what to do instead.
    """
    import psutil  # only the commands that generate data need it

    needed = n_rows * BYTES_PER_ROW
    available = psutil.virtual_memory().available
    if needed > available:
        raise ValueError(
            f"{what} would need about {_size(needed)} of memory ({n_rows:,} rows at about "
            f"{_size(BYTES_PER_ROW)} each) and {_size(available)} is available; {hint}."
        )
