"""Where a results file comes from: the commit, the machine and the date of the run."""

from __future__ import annotations

import platform
import subprocess
from datetime import UTC, datetime

__all__ = ["provenance"]


def provenance() -> dict[str, str]:
    """The commit (git, from the working directory; 'unknown' outside a checkout), the
    machine and the date (UTC) of a result."""
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                                check=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = "unknown"
    return {"commit": commit, "machine": f"{platform.node()} ({platform.machine()}, "
            f"{platform.python_implementation()} {platform.python_version()})",
            "date": datetime.now(UTC).isoformat(timespec="seconds")}
