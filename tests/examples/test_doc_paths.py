"""Every repository path the README and the docs mention exists."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# A path under one of the repository's top folders, up to a space, quote, bracket or backtick.
PATH = re.compile(r"(?<![\w/.])((?:srnn_drake|examples|docs)/[\w.*/-]*)")


def mentioned_paths(text: str) -> set[str]:
    return {match.rstrip(".,:;") for match in PATH.findall(text)}


def test_the_pattern_finds_paths_in_prose_links_and_code():
    text = ("see [x](docs/a.md), `srnn_drake/core/` and examples/run.py. Not "
            "srnn_drake.core or runs/docs/x.")
    assert mentioned_paths(text) == {"docs/a.md", "srnn_drake/core/", "examples/run.py"}


def test_every_path_in_readme_and_docs_exists():
    documents = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    missing = []
    for document in documents:
        for path in sorted(mentioned_paths(document.read_text())):
            found = any(ROOT.glob(path)) if "*" in path else (ROOT / path).exists()
            if not found:
                missing.append(f"{document.relative_to(ROOT)}: {path}")
    assert documents[1:] and not missing, missing
