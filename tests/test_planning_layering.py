"""genmos.planning is the level-agnostic core: it imports neither search level."""

from __future__ import annotations

import subprocess
import sys


def test_the_planning_core_imports_neither_level():
    code = (
        "import sys\n"
        "import genmos.planning.planners, genmos.planning.model, genmos.planning.protocols\n"
        "bad = [m for m in sys.modules if m.startswith(('genmos.local3d', 'genmos.global2d'))]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
