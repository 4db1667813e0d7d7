"""Make every call into BLAS or LAPACK kill the process, for tests/acceptance/test_determinism.py.

numpy's and scipy's wheels bundle OpenBLAS as a shared library whose public entry points
(BLAS, CBLAS, LAPACK, LAPACKE) are exported with a ``scipy_`` prefix. :func:`install`
writes a ``ud2`` instruction (an illegal-instruction trap) over the first bytes of each of
those functions in every OpenBLAS library loaded in this process, so that the first call
into any of them, from numpy (``@``, ``np.dot``, ``np.linalg``), scipy (``scipy.linalg``,
MINPACK's callers) or numba (which calls scipy's BLAS), stops the process with SIGILL; with
``faulthandler`` on, Python prints the line that made the call. A process that flies its
drops to the end under the trap used neither library. OpenBLAS's own housekeeping
(``openblas_*``, thread counts, ``xerbla``) is left callable.

Linux on x86-64 only: it reads the libraries' ELF symbol tables and patches their code
through ``mprotect`` (no compiler, no environment variable, no change of kernels).
"""

from __future__ import annotations

import ctypes
import mmap
import struct
from pathlib import Path

_UD2 = b"\x0f\x0b"
_SHT_DYNSYM = 11
_STT_FUNC = 2
_KEEP = ("openblas", "goto_", "lsame", "xerbla", "nancheck", "make_complex")


def _loaded_openblas() -> dict[str, int]:
    """Path -> load address of every OpenBLAS library mapped into this process."""
    bases: dict[str, int] = {}
    for line in Path("/proc/self/maps").read_text().splitlines():
        fields = line.split()
        if len(fields) < 6 or "openblas" not in Path(fields[5]).name:
            continue
        start = int(fields[0].split("-")[0], 16)
        if int(fields[2], 16) == 0:  # the mapping of the file's first page: the load base
            bases[fields[5]] = min(start, bases.get(fields[5], start))
    return bases


def _entry_points(path: str) -> set[int]:
    """Offsets of the exported BLAS/LAPACK functions of an ELF64 shared library."""
    data = Path(path).read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 2:
        raise RuntimeError(f"{path}: not an ELF64 file")
    (shoff,) = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", data, 0x3A)
    sections = [
        struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize) for i in range(shnum)
    ]
    offsets: set[int] = set()
    for _name, kind, _flags, _addr, off, size, link, _info, _align, entsize in sections:
        if kind != _SHT_DYNSYM:
            continue
        str_off = sections[link][4]
        for pos in range(off, off + size, entsize):
            st_name, st_info, _other, shndx, value, _size = struct.unpack_from("<IBBHQQ", data, pos)
            if st_info & 0xF != _STT_FUNC or shndx == 0 or value == 0:
                continue
            end = data.index(b"\0", str_off + st_name)
            name = data[str_off + st_name : end].decode()
            if name.startswith("scipy_") and not any(k in name for k in _KEEP):
                offsets.add(value)
    return offsets


_saved: list[tuple[int, bytes]] = []


def _write(address: int, code: bytes) -> None:
    libc = ctypes.CDLL(None, use_errno=True)
    libc.mprotect.argtypes = (ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int)
    page = mmap.PAGESIZE
    start = address & ~(page - 1)
    length = address + len(code) - start
    if libc.mprotect(start, length, mmap.PROT_READ | mmap.PROT_WRITE | mmap.PROT_EXEC) != 0:
        raise OSError(ctypes.get_errno(), "mprotect failed")
    ctypes.memmove(address, code, len(code))
    libc.mprotect(start, length, mmap.PROT_READ | mmap.PROT_EXEC)


def install() -> int:
    """Trap every BLAS/LAPACK entry point loaded now; returns how many were trapped.

    Import numpy and scipy's linear algebra first (``scipy.linalg``), so that their
    libraries are loaded; a library loaded later is not trapped.
    """
    for path, base in _loaded_openblas().items():
        for offset in sorted(_entry_points(path)):
            address = base + offset
            _saved.append((address, ctypes.string_at(address, len(_UD2))))
            _write(address, _UD2)
    return len(_saved)


def remove() -> None:
    """Undo :func:`install` (the functions' first bytes written back)."""
    while _saved:
        _write(*_saved.pop())
