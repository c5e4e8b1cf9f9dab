"""Compile CasADi Functions to C once, cache the shared library on disk, fall back to the VM.

``compiled(f)`` generates C for ``f`` (CasADi code generation), builds it with the
system C compiler (``$CC``, else ``cc``/``gcc``) into
``$GEARCTL_CACHE`` (default ``~/.cache/gearctl``), keyed by a hash of the source,
and returns the loaded ``casadi.external``. Without a compiler, when compiling
fails, or with ``GEARCTL_COMPILE=0``, it returns ``f`` itself: CasADi's virtual
machine computes the same numbers, only slower.

What the cache trusts (README, "What the compile cache trusts"): only a folder that is the
user's own (created ``0700``; a symlink, a folder of another user or one that group or others
may write is refused, and a private temporary folder is used for the process instead, with one
warning), and in it only a regular file, not a symlink, whose SHA-256 matches the sidecar
``<library>.sha256`` written when it was built. A library is built in a private temporary
folder, copied to a temporary name in the cache and renamed (so a concurrent process never sees
a partial file), its hash written the same way. A missing or wrong hash, an empty or truncated
file or a library that fails to load is rebuilt; a compiler that fails, times out
(``GEARCTL_COMPILE_TIMEOUT`` seconds, default 300) or exits 0 without output leaves the
computation on CasADi's virtual machine, with one warning.

Optimisation level by size, as measured: a large source (the 4-DOF train's shooting segment,
640 kB of C) compiles in 10 s at ``-O1`` against 18 s at ``-O2`` and runs as fast (2.7 against
3.2 ms per call; ``-O0``: 4 s, 8.8 ms; CasADi's VM: 25 ms); a small one (wang2017's period map,
0.6 s either way) runs 9 % faster at ``-O2``. So ``-O2`` below 200 kB of source, ``-O1`` above.
"""

import atexit
import hashlib
import logging
import os
import shutil
import signal
import stat
import subprocess
import tempfile
import threading
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from gearctl.errors import InputError

log = logging.getLogger(__name__)

_FLAGS = ["-shared", "-fPIC"]
_LARGE = 200_000  # characters of C: above, -O1
_TIMEOUT = 300.0  # seconds a compilation may take (GEARCTL_COMPILE_TIMEOUT)
_RATE_O2 = (0.2, 0.4)  # seconds per kB of C at -O2 (expected_seconds)
_RATE_O1 = (0.015, 0.05)  # and at -O1, above _LARGE
_warned = set()
_private = {}  # refused cache folder -> the private temporary folder used instead
_verified = {}  # library path -> (device, inode, size, mtime) of the file whose hash matched
_dir_lock = threading.Lock()


def cache_dir() -> Path:
    """The directory of the compiled libraries, as configured (not checked: see :func:`safe_cache_dir`).

    Returns
    -------
    Path
        ``$GEARCTL_CACHE``, default ``~/.cache/gearctl``.
    """
    return Path(os.environ.get("GEARCTL_CACHE") or Path.home() / ".cache" / "gearctl")


def _unsafe(folder):
    """Why ``folder`` cannot hold trusted libraries (None when it can), creating it ``0700``."""
    try:
        st = os.lstat(folder)
    except FileNotFoundError:
        try:
            folder.parent.mkdir(parents=True, exist_ok=True)
            os.mkdir(folder, 0o700)
            st = os.lstat(folder)
        except FileExistsError:
            st = os.lstat(folder)
        except OSError as exc:
            return f"cannot be created ({exc.strerror})"
    except OSError as exc:
        return f"cannot be read ({exc.strerror})"
    if stat.S_ISLNK(st.st_mode):
        return "is a symbolic link"
    if not stat.S_ISDIR(st.st_mode):
        return "is not a folder"
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        return f"belongs to another user (uid {st.st_uid})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"is writable by {'others' if st.st_mode & stat.S_IWOTH else 'its group'} (mode {stat.S_IMODE(st.st_mode):04o})"
    return None


def _remove(folder, pid):
    if os.getpid() == pid:  # not in a forked child: the parent still uses the folder
        shutil.rmtree(folder, ignore_errors=True)


def safe_cache_dir() -> Path:
    """The folder the libraries are cached in: :func:`cache_dir` when it is safe, else a private one.

    :func:`cache_dir` is created with mode ``0700``. When it is a symbolic link, not a folder,
    owned by another user, writable by its group or by others, or cannot be created, a private
    temporary folder (``tempfile.mkdtemp``, removed at exit) is used instead for this process, with
    one warning naming the folder and the reason.

    Returns
    -------
    Path or None
        The folder (None when not even a temporary folder can be made).
    """
    folder = cache_dir()
    with _dir_lock:
        if folder in _private:
            return _private[folder]
        why = _unsafe(folder)
        if why is None:
            return folder
        try:
            private = Path(tempfile.mkdtemp(prefix="gearctl-cache-"))
        except OSError as exc:
            private = None
            why += f"; no private temporary folder either ({exc.strerror})"
        if private is not None:
            atexit.register(_remove, private, os.getpid())
        _private[folder] = private
    _warn_once(
        f"gearctl: the compile cache {folder} {why}: not used; "
        + (
            f"libraries are built in {private} for this run only"
            if private
            else "using CasADi's virtual machine"
        )
    )
    return private


def compiler() -> str | None:
    """The C compiler gearctl uses.

    Returns
    -------
    str or None
        Its path (``$CC``, else ``cc``, ``gcc``, ``clang``), or ``None`` without one or when
        ``GEARCTL_COMPILE=0``.
    """
    if os.environ.get("GEARCTL_COMPILE", "1") == "0":
        return None
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def compile_timeout() -> float:
    """Seconds a compilation may take before it is stopped.

    Returns
    -------
    float
        ``$GEARCTL_COMPILE_TIMEOUT``, default 300.

    Raises
    ------
    InputError
        When the variable is not a positive number.
    """
    text = os.environ.get("GEARCTL_COMPILE_TIMEOUT", "").strip()
    if not text:
        return _TIMEOUT
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0 or value == float("inf"):
        raise InputError(
            f"GEARCTL_COMPILE_TIMEOUT: expected a positive number of seconds, got {text!r}"
        )
    return value


def _warn_once(msg):
    if msg not in _warned:
        _warned.add(msg)
        warnings.warn(msg, RuntimeWarning, stacklevel=3)


def _read_regular(path, limit=None):
    """The bytes of ``path`` if it is a regular file of this user, never following a symlink;
    with its ``os.stat_result``. None when it is missing, a symlink or anything else."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return None
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or (hasattr(os, "getuid") and st.st_uid != os.getuid()):
            return None
        return f.read(limit) if limit else f.read(), st


def _sidecar(lib):
    return lib.with_name(lib.name + ".sha256")


def verified(lib: Path) -> bool:
    """Whether the cached library ``lib`` may be loaded: a regular file of this user (not a
    symlink), not empty, whose SHA-256 is the one recorded in ``<lib>.sha256`` when it was built.

    A file already verified in this process is not hashed again while its device, inode, size
    and modification time are unchanged.

    Parameters
    ----------
    lib : Path
        The library.

    Returns
    -------
    bool
        True when it matches its recorded hash.
    """
    try:
        st = os.lstat(lib)
    except OSError:
        return False
    ident = (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)
    if stat.S_ISREG(st.st_mode) and _verified.get(lib) == ident:
        return True
    recorded = _read_regular(_sidecar(lib), 256)
    content = _read_regular(lib)
    if recorded is None or content is None or not content[0]:
        return False
    digest = hashlib.sha256(content[0]).hexdigest()
    if recorded[0].decode("ascii", "replace").strip() != digest:
        return False
    st = content[1]
    _verified[lib] = (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)
    return True


def _discard(lib):
    """Remove a cache entry (the links themselves, never what a symlink points to)."""
    _verified.pop(lib, None)
    for path in (lib, _sidecar(lib)):
        try:
            os.unlink(path)
        except FileNotFoundError:
            pass
        except OSError as exc:
            log.debug("cannot remove %s: %s", path, exc)


def _write_atomic(path, data, mode):
    """``data`` into ``path`` through a new temporary file in the same folder and a rename."""
    fd, part = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(part, mode)
        os.replace(part, path)
    except BaseException:
        Path(part).unlink(missing_ok=True)
        raise


def _run_compiler(command, timeout, cwd):
    """``(returncode, stderr)`` of the compiler, or ``(None, message)`` when it did not start or
    timed out (its whole process group is killed)."""
    try:
        proc = subprocess.Popen(
            command,
            cwd=cwd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            errors="replace",
            start_new_session=True,
        )
    except OSError as exc:
        return None, f"cannot run it ({exc.strerror})"
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except OSError:
            proc.kill()
        proc.communicate()
        return None, f"no result after {timeout:g} s (GEARCTL_COMPILE_TIMEOUT)"
    except BaseException:  # KeyboardInterrupt: do not leave the compiler running
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except OSError:
            proc.kill()
        proc.wait()
        raise
    return proc.returncode, err


def expected_seconds(characters: int) -> tuple[float, float]:
    """The range of seconds a compilation of ``characters`` of C is expected to take.

    Measured with gcc on a 2-core machine: the engines of wang2017 (86 kB of C), wang2017-gears
    (97 kB), samani2021-case1 (101 kB) and zajicek2017 (158 kB) compile at ``-O2`` in 18, 38, 37
    and 46 s (0.2 to 0.4 s per kB, the spread from the machine's load); above 200 kB, at
    ``-O1``, about 0.015 to 0.05 s per kB (the module notes).

    Parameters
    ----------
    characters : int
        Length of the C source.

    Returns
    -------
    (float, float)
        Lower and upper estimate in seconds.
    """
    low, high = _RATE_O1 if characters > _LARGE else _RATE_O2
    kb = characters / 1000
    return max(1.0, low * kb), max(2.0, high * kb)


def _announce(label, source, lib):
    """The one-line notice that a compilation starts (:func:`gearctl.progress.notice`)."""
    from gearctl.progress import notice

    low, high = expected_seconds(len(source))
    folder = str(lib.parent)
    home = str(Path.home())
    if folder.startswith(home + os.sep):
        folder = "~" + folder[len(home) :]
    notice(
        f"compiling {label} to C ({len(source) // 1000} kB), about {low:.0f}-{high:.0f} s; "
        f"cached in {folder}, so the next run starts at once"
    )


def _build(cc, source, flags, lib, label):
    """Compile ``source`` into the cache entry ``lib`` and record its hash; True on success."""
    _announce(label, source, lib)
    started = time.perf_counter()
    flags = ["-O1" if len(source) > _LARGE else "-O2", *_FLAGS, *flags]
    timeout = compile_timeout()
    with tempfile.TemporaryDirectory(prefix="gearctl-build-") as tmp:
        out = Path(tmp, "gearctl.so")
        Path(tmp, "gearctl.c").write_text(source)
        # relative names: the library's bytes do not depend on the temporary folder
        code, err = _run_compiler([cc, *flags, "-o", out.name, "gearctl.c", "-lm"], timeout, tmp)
        built = _read_regular(out) if code == 0 else None
        if code != 0 or built is None or not built[0]:
            if code is None:
                why = err
            elif code != 0:
                why = err.strip().splitlines()[-1] if err.strip() else f"exit status {code}"
            else:
                why = "it exited 0 without writing the library"
            _warn_once(
                f"gearctl: compiling with {cc} failed, using CasADi's virtual machine: {why}"
            )
            return False
        data = built[0]
    _verified.pop(lib, None)
    try:
        _write_atomic(lib, data, 0o700)
        _write_atomic(_sidecar(lib), (hashlib.sha256(data).hexdigest() + "\n").encode(), 0o600)
    except OSError as exc:
        _warn_once(f"gearctl: cannot write {lib} ({exc.strerror}), using CasADi's virtual machine")
        return False
    log.info("%s compiled in %.1f s: %s", label, time.perf_counter() - started, lib)
    return True


def shared_library(
    source: str | Callable[[], str],
    prefix: str = "gearctl",
    flags: tuple[str, ...] = (),
    key: str | None = None,
    label: str | None = None,
    rebuild: bool = False,
) -> Path | None:
    """The shared library built from the C ``source``, cached on disk by its hash.

    A cached library is returned only when :func:`verified`; otherwise it is rebuilt.

    Parameters
    ----------
    source : str or callable
        The C source; with ``key``, a callable returning it, called only when the library is
        not in the cache yet.
    prefix : str
        Start of the library's file name.
    flags : tuple of str
        Compiler flags added to the defaults.
    key : str, optional
        A text that determines the source (default the source itself).
    label : str, optional
        What the library is, for the log messages (default ``prefix``).
    rebuild : bool
        Discard the cached entry and build it again (after it failed to load).

    Returns
    -------
    Path or None
        The library, or ``None`` without a compiler or when the build fails (with one warning).
    """
    label = label or prefix
    cc = compiler()
    if cc is None:
        log.debug(
            "no C compiler (or GEARCTL_COMPILE=0): %s runs on CasADi's virtual machine", label
        )
        return None
    if key is None:
        source = source() if callable(source) else source
        key = source
    # the optimisation level follows from the source, which the key determines
    digest = hashlib.sha256((key + " ".join(flags) + ca.__version__).encode()).hexdigest()[:24]
    folder = safe_cache_dir()
    if folder is None:
        return None
    lib = folder / f"{prefix}_{digest}.so"
    if not rebuild and verified(lib):
        log.debug("%s: cached library %s", label, lib)
        return lib
    if os.path.lexists(lib) or os.path.lexists(_sidecar(lib)):
        log.info("%s: cached library %s not verified, rebuilding it", label, lib)
    if callable(source):
        source = source()
    return lib if _build(cc, source, flags, lib, label) else None


def loaded(
    source: str | Callable[[], str],
    opener: Callable[[Path], Any],
    prefix: str = "gearctl",
    flags: tuple[str, ...] = (),
    key: str | None = None,
    label: str | None = None,
) -> Any:
    """``opener(library)`` of the verified :func:`shared_library` of ``source``, rebuilt once when
    loading it fails.

    Parameters
    ----------
    source : str or callable
        As for :func:`shared_library`.
    opener : callable
        Loads the library (``ctypes.CDLL``, ``casadi.external``); an ``OSError`` or
        ``RuntimeError`` from it means the file is unusable.
    prefix, flags, key, label
        As for :func:`shared_library`.

    Returns
    -------
    object or None
        What ``opener`` returned, or ``None`` without a library (with one warning when it could
        not be loaded even after a rebuild).
    """
    for rebuild in (False, True):
        lib = shared_library(source, prefix, flags, key, label, rebuild=rebuild)
        if lib is None:
            return None
        try:
            return opener(lib)
        except (OSError, RuntimeError) as exc:
            log.info("%s: cannot load %s (%s)", label or prefix, lib, exc)
            _discard(lib)
    _warn_once(
        f"gearctl: the compiled library {lib} cannot be loaded, using CasADi's virtual machine"
    )
    return None


def generated_source(*functions: ca.Function) -> str:
    """The C source CasADi generates for ``functions`` (one file, no header).

    Parameters
    ----------
    *functions : casadi.Function
        The Functions.

    Returns
    -------
    str
        The C source.
    """
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator("gearctl_gen.c", {"with_header": False})
        for f in functions:
            gen.add(f)
        gen.generate(tmp + os.sep)
        return Path(tmp, "gearctl_gen.c").read_text()


def compiled(*functions: ca.Function) -> ca.Function | tuple[ca.Function, ...]:
    """Compiled versions of ``functions`` (one C file, one library), or the inputs unchanged.

    Parameters
    ----------
    *functions : casadi.Function
        The Functions.

    Returns
    -------
    casadi.Function or tuple of casadi.Function
        A single Function for one argument, else a tuple in the same order.
    """
    out = (
        loaded(
            generated_source(*functions),
            lambda lib: tuple(ca.external(f.name(), str(lib)) for f in functions),
            label="the functions " + ", ".join(f.name() for f in functions),
        )
        if compiler()
        else None
    )
    if out is None:
        return functions[0] if len(functions) == 1 else functions
    return out[0] if len(out) == 1 else out


_per_thread = threading.local()


def buffered(f: ca.Function) -> "Buffered":
    """The calling thread's :class:`Buffered` of ``f``, made once per thread (at most 64 kept).

    Parameters
    ----------
    f : casadi.Function
        The Function (dense inputs).

    Returns
    -------
    Buffered
        The callable.
    """
    cache = _per_thread.__dict__.setdefault("cache", {})
    b = cache.get(id(f))
    if b is None or b.function is not f:
        if len(cache) >= 64:
            cache.pop(next(iter(cache)))
        b = cache[id(f)] = Buffered(f)
    return b


class Buffered:
    """A CasADi Function called on NumPy arrays through its buffer interface (``Function.buffer``).

    Calling a Function with NumPy arguments converts every argument to a DM and every result back,
    about 0.1 ms per call; through pre-allocated buffers a call costs ~20 us, which is what a
    64-step shooting segment itself costs. Arguments are arrays (or scalars) with the input's
    number of entries, read in column-major order (an input of a mapped Function may be given once
    for all its columns, as CasADi allows); results are new arrays of each output's dense shape.
    Not thread-safe: one object per thread (:func:`buffered`).

    Parameters
    ----------
    f : casadi.Function
        The Function (dense inputs).
    """

    def __init__(self, f: ca.Function):
        self.function = f
        self._buffer, self._evaluate = f.buffer()
        self._args = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self._results = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i, a in enumerate(self._args):
            if f.nnz_in(i) != f.numel_in(i):
                raise ValueError(f"Buffered: input {i} of {f.name()} is not dense")
            self._buffer.set_arg(i, memoryview(a))
        for i, a in enumerate(self._results):
            self._buffer.set_res(i, memoryview(a))
        self._layout = []  # per output: its shape, and where its nonzeros go when it is sparse
        for i in range(f.n_out()):
            sp = f.sparsity_out(i)
            self._layout.append(
                (sp.shape, None if sp.is_dense() else tuple(np.array(v) for v in sp.get_triplet()))
            )

    def __call__(self, *args: Any) -> tuple[np.ndarray, ...]:
        for a, arg in zip(args, self._args):
            v = np.ravel(a, order="F")
            if (
                v.size != arg.size and v.size and arg.size % v.size == 0
            ):  # a mapped Function's shared input
                v = np.tile(v, arg.size // v.size)
            arg[:] = v
        self._evaluate()
        out = []
        for r, (shape, where) in zip(self._results, self._layout):
            if where is None:
                out.append(r.reshape(shape, order="F").copy())
            else:
                dense = np.zeros(shape)
                dense[where] = r
                out.append(dense)
        return tuple(out)
