"""Every name a module exports has a numpydoc docstring that numpydoc's validator accepts.

tests/integration/test_api.py checks the public API (``dropsim.__all__``) as a user reads it:
units, examples. This file checks the rest of the library to a smaller set of rules: every
object in every dropsim module's ``__all__`` that the module itself defines (a re-exported
name is checked in its home) is run through ``numpydoc.validate.validate`` and must raise none
of :data:`CHECKED` (docs/reference/design.md#the-bounds-ci-keeps).

One reading is numpydoc's convention rather than the validator's: a dataclass documents its
fields, which are its constructor's parameters, under ``Attributes``, so for a class a
parameter named there (or private, with a leading underscore) counts as documented.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from collections.abc import Iterator

import pytest

import dropsim

numpydoc_validate = pytest.importorskip("numpydoc.validate")
docscrape = pytest.importorskip("numpydoc.docscrape")

#: The numpydoc error codes checked, with what each means.
CHECKED = {
    "GL01": "the docstring's text starts on the line after the opening quotes",
    "GL02": "the closing quotes on a line of their own",
    "GL03": "no double blank line",
    "GL05": "no tab",
    "GL06": "only numpydoc's section names",
    "GL07": "sections in numpydoc's order",
    "GL08": "a docstring",
    "GL09": "a deprecation warning before the extended summary",
    "GL10": "reST directives with two colons",
    "SS01": "a summary",
    "SS02": "the summary starts with a capital letter",
    "SS03": "the summary ends with a full stop",
    "SS04": "the summary has no heading whitespace",
    "PR01": "every parameter documented",
    "PR02": "no documented parameter the signature does not have",
    "PR03": "the parameters documented in the signature's order",
    "PR05": "no parameter type ending in a full stop",
    "PR06": "numpydoc's type names (int, bool, str)",
    "PR08": "a parameter's description starts with a capital letter",
    "PR10": "a space before the colon of a parameter",
    "RT04": "a return description starts with a capital letter",
    "YD01": "a Yields section for a generator",
}


def _exported() -> Iterator[tuple[str, object]]:
    for info in pkgutil.walk_packages(dropsim.__path__, "dropsim."):
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if getattr(obj, "__module__", None) == info.name:
                yield f"{info.name}.{name}", obj


EXPORTED = sorted(_exported(), key=lambda item: item[0])


def _documented_as_attributes(obj: object) -> set[str]:
    """The names a class's docstring documents under Attributes."""
    doc = docscrape.NumpyDocString(inspect.getdoc(obj) or "")
    return {n.strip() for entry in doc["Attributes"] for n in entry.name.split(",")}


def _errors(qualname: str, obj: object) -> list[str]:
    result = numpydoc_validate.validate(qualname)
    errors = [(code, msg) for code, msg in result["errors"] if code in CHECKED]
    if inspect.isclass(obj) and any(code == "PR01" for code, _ in errors):
        errors = [(c, m) for c, m in errors if c != "PR01"]
        documented = _documented_as_attributes(obj)
        params = inspect.signature(obj).parameters.values()
        documented |= {p.name for p in params if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}
        missing = sorted(
            p.name
            for p in params
            if p.name not in documented
            and not p.name.startswith("_")
            and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
        )
        if missing:
            errors.append(
                ("PR01", f"Parameters {missing} documented neither as such nor as attributes")
            )
    return [f"{code} {msg}" for code, msg in errors]


def test_the_modules_export_something_to_check() -> None:
    assert len(EXPORTED) > 100  # 119 on the merge of issue 22's split


@pytest.mark.parametrize(
    ("qualname", "obj"),
    [
        pytest.param(
            q,
            obj,
            id=q,
        )
        for q, obj in EXPORTED
    ],
)
def test_the_docstring_passes_numpydoc(qualname: str, obj: object) -> None:
    errors = _errors(qualname, obj)
    assert not errors, f"{qualname}:\n" + "\n".join(errors)
