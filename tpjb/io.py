"""Files in and out safely: every output goes through ``atomic_output``, every input
through ``read_input``.

A file is written under a fresh, unique temporary name in its own folder (``mkstemp``:
created with O_EXCL, so a symlink planted at a guessed temporary name is never followed), then
renamed over the target in one step (``os.replace``, atomic on POSIX). A crash, Ctrl-C or a
full disk therefore leaves the old file or the new one, never a half-written one, and no
temporary name is left behind. ``check_output_dir`` / ``check_output_file`` test a target
before any work starts, so a finished computation is never lost to a bad path.

Reading: ``read_input`` (``read_text``) is the one opener of every input file and store
record: regular files only (a FIFO, a device such as ``/dev/zero`` or a socket is refused
before it can block or stream forever), a size cap counted as the bytes arrive, links
followed only where the caller allows it (a user's input path, never a store's record).
``loads_json`` parses JSON behind a nesting-depth cap.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .errors import ConfigError, FileTooLarge, MissingFile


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


def check_output_dir(path, what: str, create: bool = True) -> Path:
    """``path`` as a folder to write into: created if missing (with its parents), else an
    existing writable folder. A file there, or an unwritable place, is a ConfigError.
    ``create=False`` checks a missing folder could be created (its nearest existing parent
    is a writable folder) and leaves it missing: nothing is made for a command that may
    still be refused (a scheduler that does not answer)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{what}: {path} exists and is not a folder")
    if not create and not path.exists():
        parent = next((p for p in path.absolute().parents if p.exists()), None)
        if parent is None or not parent.is_dir():
            raise ConfigError(f"{what}: cannot create the folder {path} ({parent} is not a folder)")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise ConfigError(f"{what}: cannot create the folder {path} ({parent} is not writable)")
        return path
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


# -- reading input files safely ----------------------------------------------------------
MiB = 1 << 20
TEXT_MAX_BYTES = 16 * MiB  # a case, rotor, space or network TOML, a CSV of points or rows
JSON_MAX_DEPTH = 64  # nesting of a JSON header or file: the toolkit's own need under 10


def _size(n: int) -> str:
    return f"{n / MiB:g} MiB" if n >= MiB else f"{n} bytes"


def read_input(path, what: str, max_bytes: int = TEXT_MAX_BYTES, *, follow_links: bool = True) -> bytes:
    """The bytes of the regular file ``path``, read safely: the one opener of every input file
    and store record. ``lstat`` first, then ``open`` with ``O_NONBLOCK`` (a FIFO swapped in
    never blocks) and, where ``follow_links`` is false (store records and manifests: a link
    there would read outside the store), ``O_NOFOLLOW``; what was opened is checked again
    with ``fstat``. A user's input path may be a link, but only to a regular file. At most
    ``max_bytes`` are read, counted as the file streams (``st_size`` is 0 for a device or a
    FIFO, and a file may grow while it is read). Every refusal is one ConfigError line
    naming ``what`` and the file (``MissingFile`` for one that is not there,
    ``FileTooLarge`` for one over the cap)."""
    import stat

    path = Path(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        raise MissingFile(what, path) from None
    except OSError as e:
        raise ConfigError(f"{what}: cannot read {path} ({e.strerror})") from None
    if stat.S_ISLNK(st.st_mode):
        if not follow_links:
            raise ConfigError(f"{what}: {path} is a symbolic link, refused (it could lead "
                              "outside the folder it is read from)")
        try:
            st = os.stat(path)
        except OSError:
            raise ConfigError(f"{what}: {path} is a broken symbolic link") from None
    _check_regular(st.st_mode, path, what)
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0) | \
        (0 if follow_links else getattr(os, "O_NOFOLLOW", 0))
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise MissingFile(what, path) from None
    except OSError as e:
        raise ConfigError(f"{what}: cannot read {path} ({e.strerror})") from None
    try:
        now = os.fstat(fd)  # what was opened, if the path was swapped since the lstat
        _check_regular(now.st_mode, path, what)
        if (now.st_dev, now.st_ino) != (st.st_dev, st.st_ino):
            raise ConfigError(f"{what}: {path} changed while it was opened, refused")
        chunks, n = [], 0
        while True:
            chunk = os.read(fd, min(4 * MiB, max_bytes + 1 - n))
            if not chunk:
                break
            n += len(chunk)
            if n > max_bytes:
                raise FileTooLarge(f"{what}: {path} is larger than {_size(max_bytes)}, refused")
            chunks.append(chunk)
    except OSError as e:
        raise ConfigError(f"{what}: cannot read {path} ({e.strerror})") from None
    finally:
        os.close(fd)
    return b"".join(chunks)


def _check_regular(mode: int, path, what: str) -> None:
    import stat

    if stat.S_ISDIR(mode):
        raise ConfigError(f"{what}: {path} is a folder, expected a file")
    if not stat.S_ISREG(mode):
        kind = ("a FIFO" if stat.S_ISFIFO(mode) else "a device" if stat.S_ISCHR(mode) or
                stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode) else "not a file")
        raise ConfigError(f"{what}: {path} is {kind}, not a regular file, refused")


def read_text(path, what: str, max_bytes: int = TEXT_MAX_BYTES, *, follow_links: bool = True) -> str:
    """``read_input`` decoded as UTF-8 (a file that is not text: one ConfigError line)."""
    try:
        return read_input(path, what, max_bytes, follow_links=follow_links).decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{what}: {path} is not a text file (UTF-8)") from None


def check_json_depth(text: str, what: str, max_depth: int = JSON_MAX_DEPTH) -> None:
    """ConfigError where the JSON ``text`` nests arrays and objects deeper than
    ``max_depth`` (checked before parsing: a crafted header of 1e6 brackets would otherwise
    exhaust the parser's recursion)."""
    import re

    depth = 0
    for c in re.sub(r'[^\[\]{}]', "", re.sub(r'"(?:[^"\\]|\\.)*"', "", text)):
        depth += 1 if c in "[{" else -1
        if depth > max_depth:
            raise ConfigError(f"{what}: nested deeper than {max_depth} levels, refused")


def loads_json(text: str, what: str, max_depth: int = JSON_MAX_DEPTH):
    """``json.loads`` behind ``check_json_depth``; bad JSON (or an integer of thousands of
    digits) is one ConfigError line naming ``what``."""
    import json

    check_json_depth(text, what, max_depth)
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise ConfigError(f"{what}: not valid JSON ({e})") from None
    except (ValueError, RecursionError) as e:
        raise ConfigError(f"{what}: not a readable JSON file ({e})") from None


def zip_entry_count(data: bytes) -> int | None:
    """The number of entries a zip file's end-of-central-directory record declares, read
    before ``zipfile`` parses the directory (a crafted file of millions of empty entries
    takes gigabytes as ``ZipInfo`` objects); None where there is no such record, 65535 or
    more for a ZIP64 file."""
    at = data.rfind(b"PK\x05\x06", max(0, len(data) - 22 - 65535))
    if at < 0 or len(data) < at + 22:
        return None
    return int.from_bytes(data[at + 10:at + 12], "little")
