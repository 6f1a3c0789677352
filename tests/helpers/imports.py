"""What a fresh interpreter has imported after running some code."""

import os
import subprocess
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]


def heavy_modules_after(code, modules=("torch", "skorch")):
    """Which of ``modules`` a fresh Python (this checkout's skcross first on the
    path) has loaded once ``code`` has run."""
    probe = (
        f"{code}\nimport sys\nprint(sorted(m for m in {tuple(modules)!r} if m in sys.modules))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, env=env, check=True
    ).stdout
    return out.strip().splitlines()[-1]
