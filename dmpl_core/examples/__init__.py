"""The bundled example policies (policy documents), shipped inside the package.

``example_path("cake_vendor")`` is the file of one example; ``example_names()`` lists them. The
repository's ``examples/`` folder links to these files, so ``dmpl chat examples/gcd.json`` works
from a checkout and ``example_path`` works from an installed package.
"""

from __future__ import annotations

from pathlib import Path

from dmpl_core.errors import DmplError

EXAMPLES_DIR = Path(__file__).resolve().parent
"""The folder that holds the bundled ``*.json`` policy documents."""


def example_names() -> list[str]:
    """The names of the bundled examples (file names without ``.json``), sorted."""
    return sorted(p.stem for p in EXAMPLES_DIR.glob("*.json"))


def example_path(name: str) -> Path:
    """The file of the bundled example ``name`` (``"gcd"`` or ``"gcd.json"``).

    Raises :class:`DmplError` naming the examples there are when ``name`` is not one of them.
    """
    stem = name[:-5] if name.endswith(".json") else name
    path = EXAMPLES_DIR / f"{stem}.json"
    if "/" in stem or "\\" in stem or not stem or not path.is_file():
        raise DmplError(f"there is no bundled example {name!r}; the examples are: "
                        + ", ".join(example_names()))
    return path
