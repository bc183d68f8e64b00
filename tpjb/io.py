"""Writing result files safely: every output goes through ``atomic_output``.

A file is written under a fresh, unique temporary name in its own folder (``mkstemp``:
created with O_EXCL, so a symlink planted at a guessed temporary name is never followed), then
renamed over the target in one step (``os.replace``, atomic on POSIX). A crash, Ctrl-C or a
full disk therefore leaves the old file or the new one, never a half-written one, and no
temporary name is left behind. ``check_output_dir`` / ``check_output_file`` test a target
before any work starts, so a finished computation is never lost to a bad path.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .errors import ConfigError


@contextmanager
def atomic_output(path, what: str = "output"):
    """Yield a temporary ``Path`` beside ``path``; on success it is renamed onto ``path``.

    Write the file by name (``savefig(tmp)``, ``Function.save(str(tmp))``, ``open(tmp)``).
    OS errors (disk full, no permission) become a one-line ConfigError naming ``what``."""
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as e:
        raise ConfigError(f"{what}: cannot write into {path.parent} ({e.strerror})") from None
    os.close(fd)
    tmp = Path(tmp)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would make results private
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as e:
        raise ConfigError(f"{what}: cannot write {path} ({e.strerror})") from None
    finally:
        tmp.unlink(missing_ok=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path, text: str, what: str = "output") -> Path:
    """``text`` into ``path`` through ``atomic_output``."""
    with atomic_output(path, what) as tmp:
        tmp.write_text(text)
    return Path(path)


def save_figure(fig, path, what: str = "plot", **savefig) -> Path:
    """A matplotlib figure as PNG into ``path`` through ``atomic_output``; the figure is
    closed either way."""
    import matplotlib.pyplot as plt

    try:
        with atomic_output(path, what) as tmp:
            fig.savefig(tmp, format="png", **savefig)
    finally:
        plt.close(fig)
    return Path(path)


def check_output_dir(path, what: str) -> Path:
    """``path`` as a folder to write into: created if missing (with its parents), else an
    existing writable folder. A file there, or an unwritable place, is a ConfigError."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{what}: {path} exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"{what}: cannot create the folder {path} ({e.strerror})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ConfigError(f"{what}: the folder {path} is not writable")
    return path


def check_output_file(path, what: str) -> Path:
    """``path`` as a file to (over)write: its folder exists and is writable, and it is not a
    folder itself."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{what}: {path} is a folder, expected a file name")
    parent = path.parent
    if not parent.is_dir():
        raise ConfigError(f"{what}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{what}: the folder {parent} is not writable")
    return path
