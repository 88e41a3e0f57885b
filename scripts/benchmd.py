"""Write one benchmark's section into ``docs/benchmarks.md``.

Every benchmark script owns one section, delimited by HTML comments, and rewrites
only that section, so the scripts can run in any order.

    from benchmd import machine_line, write_section
    write_section("tta", "## TTA-GEP cost map\n...table...")
"""

from __future__ import annotations

import os
import platform
import re
import subprocess
import time
from pathlib import Path

import numpy as np
from numba import njit

DOC = Path(__file__).resolve().parent.parent / "docs" / "benchmarks.md"
HEADER = (
    "# Benchmarks\n\n"
    "Measured by the scripts under `scripts/`; each section names its command and machine. "
    "Targets come from the issues; a missed target is reported as measured.\n"
)


def machine_line() -> str:
    """One line describing this machine: CPU model, cores, Python and load average."""
    cpu = platform.processor() or platform.machine()
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        m = re.search(r"Model name:\s*(.+)", out)
        if m:
            cpu = m.group(1).strip()
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"load average {load:.2f} at start")


@njit(cache=True)
def _probe_kernel(a: np.ndarray, steps: int) -> float:
    """``steps`` dependent pseudo-random reads of ``a`` (an LCG picks each index from
    the last value read), the access pattern of a graph search over a big map."""
    mask = a.shape[0] - 1
    i, acc = 1, 0.0
    for _ in range(steps):
        i = (i * 1103515245 + 12345 + int(acc)) & mask
        acc = acc * 0.5 + a[i]
    return acc


def speed_probe_ms(repeats: int = 5) -> float:
    """Median ms of a fixed single-thread kernel (4 M dependent reads over a 16 MB
    float32 array), to tell how fast this machine runs now: on a shared virtual machine
    the same code's CPU time can change between hours."""
    a = np.random.default_rng(0).random(1 << 22).astype(np.float32)
    _probe_kernel(a, 10)  # compile or load the cached kernel
    times = []
    for _ in range(repeats):
        t = time.thread_time()
        _probe_kernel(a, 1 << 22)
        times.append(time.thread_time() - t)
    return 1e3 * float(np.median(times))


def write_section(name: str, markdown: str, doc: Path = DOC) -> Path:
    """Replace (or append) the section ``name`` of ``doc`` with ``markdown``."""
    begin, end = f"<!-- BEGIN {name} -->", f"<!-- END {name} -->"
    text = doc.read_text() if doc.exists() else HEADER
    block = f"{begin}\n{markdown.strip()}\n{end}"
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    text = pattern.sub(lambda _: block, text) if pattern.search(text) else \
        text.rstrip() + "\n\n" + block + "\n"
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text(text)
    return doc
