"""The files a scenario's keys name, read once and recorded by their digest."""

from __future__ import annotations

import hashlib
import posixpath
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from dropsim.io.fields import FieldReader

from dropsim.io.safe_yaml import (
    YamlFileError,
    cut,
    read_text_file,
)
from dropsim.scenario import (
    InputFile,
)


class InputFiles:
    """The one place a scenario's files are read: every file a key names (a sounding, an
    ensemble member, a vehicle file, and any file a later key names) is read here and
    recorded as an :class:`~dropsim.scenario.InputFile`, in the order the scenario names
    them.

    A scenario read from a campaign folder (``copies``) reads no file of its own: each name
    is looked up among the folder's copies (``inputs.zip``, :mod:`dropsim.io.campaign_folder`),
    which must hold it with the same digest.

    Parameters
    ----------
    copies : InputSource or None
        The copies, for a scenario read from a campaign folder.
    """

    def __init__(self, copies: InputSource | None = None) -> None:
        self.source = copies
        self.copies = None if copies is None else {f.name: f for f in copies.files}
        self.files: list[InputFile] = []

    @staticmethod
    def name_of(written: str, rel_dir: str) -> str:
        """The name a key's value resolves to: relative to the scenario's folder, normalised
        (absolute names stay absolute)."""
        if posixpath.isabs(written) or not rel_dir:
            return posixpath.normpath(written or ".")
        return posixpath.normpath(posixpath.join(rel_dir, written))

    def read_text(
        self, r: FieldReader, written: str, key: str, *, max_bytes: int, what: str, limit: str
    ) -> tuple[Path, str]:
        """The path read (for messages) and the UTF-8 text of the file ``written`` names at
        ``key``; a file that cannot be read is a :class:`ScenarioError` at that key."""
        name = self.name_of(written, r.rel_dir)
        if self.source is not None and self.copies is not None:
            expected = self.copies.get(name)
            if expected is None:
                raise r.error(
                    key, f"{what} {cut(name, 200)}: not among the campaign folder's input copies"
                )
            path = Path(expected.path)
            data = self.source.read(expected)
            digest = hashlib.sha256(data).hexdigest()
            if digest != expected.sha256:
                raise r.error(
                    key,
                    f"{path}: this copy of the input file {cut(name, 200)} differs from the "
                    "digest the campaign recorded (edited or damaged)",
                )
            if len(data) > max_bytes:
                raise r.error(key, f"{what} {path}: larger than {max_bytes} bytes ({limit})")
            try:
                text = data.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise r.error(key, f"{what} {path}: not UTF-8 text (byte {exc.start})") from None
        else:
            path = Path(written) if Path(written).is_absolute() else r.base_dir / written
            try:
                text = read_text_file(path, max_bytes=max_bytes, what=what, limit=limit)
            except YamlFileError as exc:
                raise r.error(key, f"{what} {cut(str(path), 200)}: {exc.reason}") from None
            data = text.encode("utf-8")  # the file's very bytes: it decoded as strict UTF-8
            digest = hashlib.sha256(data).hexdigest()
        self.files.append(
            InputFile(
                key=r.scope + key, name=name, sha256=digest, size_bytes=len(data), path=str(path)
            )
        )
        return path, text

    def read_bytes(
        self, r: FieldReader, written: str, key: str, *, max_bytes: int, what: str, limit: str
    ) -> tuple[Path, bytes]:
        """The path read (for messages) and the bytes of the (binary) file ``written``
        names at ``key``, recorded like :meth:`read_text`'s."""
        name = self.name_of(written, r.rel_dir)
        if self.source is not None and self.copies is not None:
            expected = self.copies.get(name)
            if expected is None:
                raise r.error(
                    key, f"{what} {cut(name, 200)}: not among the campaign folder's input copies"
                )
            path, data = Path(expected.path), self.source.read(expected)
            if hashlib.sha256(data).hexdigest() != expected.sha256:
                raise r.error(
                    key,
                    f"{path}: this copy of the input file {cut(name, 200)} differs from the "
                    "digest the campaign recorded (edited or damaged)",
                )
        else:
            path = Path(written) if Path(written).is_absolute() else r.base_dir / written
            try:
                size = path.stat().st_size
                if size > max_bytes:
                    raise r.error(key, f"{what} {path}: larger than {max_bytes} bytes ({limit})")
                data = path.read_bytes()
            except OSError as exc:
                raise r.error(
                    key, f"{what} {cut(str(path), 200)}: cannot be read ({exc.strerror or exc})"
                ) from None
        if len(data) > max_bytes:
            raise r.error(key, f"{what} {path}: larger than {max_bytes} bytes ({limit})")
        self.files.append(
            InputFile(
                key=r.scope + key,
                name=name,
                sha256=hashlib.sha256(data).hexdigest(),
                size_bytes=len(data),
                path=str(path),
            )
        )
        return path, data

    def csv_names(self, r: FieldReader, written: str, key: str) -> tuple[Path, list[str]]:
        """The folder ``written`` names at ``key`` (for messages) and the names of its
        ``*.csv`` files relative to it, sorted."""
        folder = self.name_of(written, r.rel_dir)
        if self.copies is not None:
            names = sorted(
                posixpath.basename(n)
                for n in self.copies
                if posixpath.dirname(n) == folder and n.endswith(".csv")
            )
            return Path(folder), names
        path = Path(written) if Path(written).is_absolute() else r.base_dir / written
        if not path.is_dir():
            raise r.error(key, f"no such folder {str(path)!r} (expected a list or a folder)")
        return path, sorted(f.name for f in path.glob("*.csv"))


class InputSource(Protocol):
    """Copies of a scenario's input files (a campaign folder's ``inputs.zip``,
    :class:`dropsim.io.campaign_folder.InputCopies`)."""

    @property
    def files(self) -> Sequence[InputFile]:
        """Every input file, in the order the scenario names them."""
        ...

    def read(self, f: InputFile) -> bytes:
        """The bytes of the copy of ``f``."""
        ...
