"""The load average as the bench scripts print it beside their figures: this host's speed
drifts with what else runs, and a timing means little without the load it was taken under."""
from __future__ import annotations

import os


def load_tag() -> str:
    """'[load 1.23]', the one-minute load average."""
    return f'[load {os.getloadavg()[0]:.2f}]'
