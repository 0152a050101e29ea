"""The numbers the README and the docs quote, and the committed results files they must come from.

Every user page (README.md, docs/*.md but the history pages) quotes measured numbers only from a
results file of the current release (``benchmarks/results/*.json``, each with its ``mauav_version``
and the ``command`` that wrote it), or inside a history region that names its release::

    <!-- history: 0.10.0 -->
    ... numbers measured with mauav 0.10.0 ...
    <!-- /history -->

``python benchmarks/docs_numbers.py`` lists every quoted number with no source (exit 1 if any);
``tests/test_docs.py`` runs the same check, so a number changed by hand fails the suite.
"""

import json
import math
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
HISTORY_PAGES = ("docs/study.md", "docs/results.md")
"""Pages that are history as a whole (what was tried; results by release): their numbers are not checked."""

_HISTORY = re.compile(r"<!-- history: (\d+\.\d+\.\d+) -->(.*?)<!-- /history -->", re.S)
_MINUTES = re.compile(r"\b(\d+) min (\d+(?:\.\d+)?) s\b")
_OPTION_VALUE = re.compile(r"(?:--[\w-]+[ =]|=)(\d+(?:\.\d+)?)\b")
_NUMBER = re.compile(r"(?<![\w.])(\d+\.\d+)\s?(ms|s|x|%|J|GiB|MiB)(?![\w])")


def user_pages() -> list[Path]:
    """The pages whose numbers are checked."""
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), ROOT / "src/mauav/weights/README.md"]
    return [p for p in pages if p.relative_to(ROOT).as_posix() not in HISTORY_PAGES]


def current_version() -> str:
    text = (ROOT / "src" / "mauav" / "__init__.py").read_text()
    return re.search(r'__version__ = "([^"]+)"', text).group(1)


def results_files(version: str | None = None) -> dict[str, dict]:
    """The committed results files of ``version`` (default: the current release), by file name."""
    version = version or current_version()
    out = {}
    for path in sorted(RESULTS.glob("*.json")):
        doc = json.loads(path.read_text())
        if isinstance(doc, dict) and doc.get("mauav_version") == version:
            out[path.name] = doc
    return out


def _values(doc, out: list[float]) -> list[float]:
    if isinstance(doc, bool):
        return out
    if isinstance(doc, int | float):
        if math.isfinite(doc):
            out.append(float(doc))
    elif isinstance(doc, dict):
        for value in doc.values():
            _values(value, out)
    elif isinstance(doc, list):
        for value in doc:
            _values(value, out)
    return out


def quoted_numbers(text: str) -> list[tuple[int, str, float, float]]:
    """(line, token, value, tolerance) of each measured number outside history regions."""
    masked = _HISTORY.sub(lambda m: "\n" * m.group(0).count("\n"), text)
    found = []
    for lineno, line in enumerate(masked.splitlines(), 1):
        for m in _MINUTES.finditer(line):
            found.append((lineno, m.group(0), 60 * int(m.group(1)) + float(m.group(2)), 0.5))
        line = _MINUTES.sub("", line)
        given = {float(v) for v in _OPTION_VALUE.findall(line)}  # a number the line's command sets
        for m in _NUMBER.finditer(line):
            digits = m.group(1)
            if float(digits) in given:
                continue
            decimals = len(digits.split(".")[1])
            found.append((lineno, m.group(0), float(digits), 0.5 * 10**-decimals + 1e-12))
    return found


def _matches(value: float, tolerance: float, unit_token: str, pool: list[float]) -> bool:
    scale = (
        (1.0, 100.0) if unit_token.endswith("%") else (1.0, 1000.0) if unit_token.endswith("ms") else (1.0,)
    )
    return any(abs(v * s - value) <= tolerance * (1 + 1e-9) for v in pool for s in scale)


def unsourced(pages: list[Path] | None = None, texts: dict[str, str] | None = None) -> list[str]:
    """``page:line: token`` of every quoted number no results file of the current release holds."""
    pool = _values(list(results_files().values()), [])
    problems = []
    items = (
        texts.items()
        if texts is not None
        else ((str(p.relative_to(ROOT)), p.read_text()) for p in pages or user_pages())
    )
    for name, text in items:
        for version in _HISTORY.findall(text):
            if version[0] == current_version():
                problems.append(f"{name}: a history region names the current release {version[0]}")
        for lineno, token, value, tolerance in quoted_numbers(text):
            if not _matches(value, tolerance, token, pool):
                problems.append(f"{name}:{lineno}: {token}")
    return problems


def main() -> int:
    problems = unsourced()
    for line in problems:
        print(line)
    print(
        f"{len(problems)} quoted number(s) without a results file of mauav {current_version()}",
        file=sys.stderr,
    )
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
