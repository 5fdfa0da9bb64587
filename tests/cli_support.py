"""The command line as a user meets it: ``python -m fusion_arch …`` in a fresh process."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


def fusion_arch(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``fusion-arch`` with ``args`` (progress quiet: ``CI`` set; no debug tracebacks)."""
    env = {**os.environ, "CI": "1"}
    env.pop("FUSION_ARCH_DEBUG", None)
    return subprocess.run(
        [sys.executable, "-m", "fusion_arch", *args],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=cwd,
        check=False,
    )
