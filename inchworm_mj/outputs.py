"""Writing results atomically (temp file + rename) and converting SI to the file units."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any, Iterable, Iterator, Sequence

from inchworm_mj.params import ZERO_C_IN_K
from inchworm_mj.recording import Result

# trajectory.csv columns: (column, SI source column, scale, offset)
TRAJECTORY_COLUMNS = (
    ("t_s", "t_s", 1.0, 0.0),
    ("current_a", "current_a", 1.0, 0.0),
    ("sma_temp_c", "sma_temp_k", 1.0, -ZERO_C_IN_K),
    ("martensite_frac", "martensite_frac", 1.0, 0.0),
    ("sma_force_n", "sma_force_n", 1.0, 0.0),
    ("sma_length_mm", "sma_length_m", 1e3, 0.0),
    ("rear_x_mm", "rear_x_m", 1e3, 0.0),
    ("front_x_mm", "front_x_m", 1e3, 0.0),
    ("com_x_mm", "com_x_m", 1e3, 0.0),
    ("rear_z_mm", "rear_z_m", 1e3, 0.0),
    ("front_z_mm", "front_z_m", 1e3, 0.0),
    ("rear_stuck", "rear_stuck", 1.0, 0.0),
    ("front_stuck", "front_stuck", 1.0, 0.0),
    ("rear_bristles_touching", "rear_bristles_touching", 1.0, 0.0),
    ("front_bristles_touching", "front_bristles_touching", 1.0, 0.0),
)


@contextlib.contextmanager
def atomic_path(path: Path | str) -> Iterator[Path]:
    """A temp file next to ``path`` to write to: renamed onto ``path`` on success, removed on error."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it 0600; results are ordinary files
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: Path | str, payload: bytes) -> None:
    """Write ``payload`` to ``path`` so that readers never see a partial file."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(payload)


def write_csv(path: Path | str, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])
    atomic_write_bytes(path, buf.getvalue().encode())


def write_json(path: Path | str, obj: Any) -> None:
    atomic_write_bytes(path, (json.dumps(obj, indent=2, sort_keys=False) + "\n").encode())


def trajectory_rows(result: Result) -> list[list[float]]:
    """Trajectory in file units, one list per sample, in :data:`TRAJECTORY_COLUMNS` order."""
    names = result.trajectory.names
    idx = [names.index(src) for _, src, _, _ in TRAJECTORY_COLUMNS]
    return [[float(r[i]) * scale + offset for i, (_, _, scale, offset) in zip(idx, TRAJECTORY_COLUMNS)]
            for r in result.trajectory.rows]


def write_trajectory(path: Path | str, result: Result) -> None:
    write_csv(path, [c[0] for c in TRAJECTORY_COLUMNS], trajectory_rows(result))


def subplots(*args: Any, figsize: tuple[float, float] | None = None, **kwargs: Any) -> tuple[Any, Any]:
    """A matplotlib Figure and its axes (``Figure.subplots`` arguments), drawn off-screen by Agg; matplotlib is
    imported on first use, and pyplot never (it is slow to import and keeps figures alive)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kwargs)


def save_figure(fig: Any, path: Path | str) -> None:
    """Save a figure atomically (format from the file ending)."""
    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".") or "png", dpi=120, bbox_inches="tight")
    atomic_write_bytes(path, buf.getvalue())
