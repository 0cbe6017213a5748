"""Provenance: the commit (and uncommitted changes) of the code a run trains with, for its ``results.json``
and ``source.diff``."""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

_SOURCE_DIRS = ("sb3_magac", "wrappers", "zoo")  # the package's folders in a checkout (setup.cfg's package_dir)


class _PackageGit:
    """``git`` in the checkout under ``root`` that tracks the package's folders (``paths``), for
    :func:`checkout_commit` and :func:`checkout_diff`; :meth:`of` gives None when git does not track them."""

    def __init__(self, root: Path, paths: list[str]) -> None:
        self.root, self.paths = root, paths

    def __call__(self, *args: str) -> Any:
        import subprocess

        return subprocess.run(["git", *args], cwd=self.root, text=True, capture_output=True, timeout=10)

    @classmethod
    def of(cls, root: Path) -> _PackageGit | None:
        """Raises ``OSError`` / ``SubprocessError`` as git does (no git, a hung call)."""
        git = cls(root, [d for d in _SOURCE_DIRS if (root / d).is_dir()])
        if not git.paths or git("ls-files", "--error-unmatch", "--", f"{git.paths[0]}/__init__.py").returncode != 0:
            return None
        return git


def checkout_commit(root: Path) -> str | None:
    """``git rev-parse --short HEAD`` of the checkout that tracks the package's folders under ``root``, with
    ``+dirty`` when they have uncommitted changes; None when git does not track them there (a wheel unpacked
    into a venv that lies inside some other checkout is not that checkout's code)."""
    import subprocess

    try:
        if (git := _PackageGit.of(root)) is None:
            return None
        head = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--", *git.paths).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    commit = head.stdout.strip() if head.returncode == 0 else ""
    return (commit + ("+dirty" if dirty else "")) or None


def checkout_diff(root: Path) -> str | None:
    """What ``+dirty`` stands for: the uncommitted changes to the package's folders under ``root`` as one patch
    (``git diff HEAD``, then each untracked file as a new file), so a run of uncommitted code can be replayed
    with ``git apply`` on its commit. None when there are none or git does not track the folders there."""
    import subprocess

    try:
        if (git := _PackageGit.of(root)) is None:
            return None
        parts = [git("diff", "HEAD", "--", *git.paths).stdout]
        untracked = git("ls-files", "--others", "--exclude-standard", "--", *git.paths).stdout.split("\n")
        parts += [git("diff", "--no-index", "--", "/dev/null", f).stdout for f in untracked if f]
    except (OSError, subprocess.SubprocessError):
        return None
    return "".join(parts) or None


def installed_commit(direct_url: dict[str, Any] | None) -> str | None:
    """The commit a non-editable install came from, from pip's PEP 610 record (``direct_url.json``): the
    ``vcs_info`` commit of a ``pip install git+...``, or the current HEAD of the local checkout it was built
    from (``pip install /path/to/sb3-magac``; that checkout may have moved on since, so a run's record names
    it as ``<commit> (from <path>)``). None for an install from an index or an archive, or no record."""
    if not isinstance(direct_url, dict):
        return None
    vcs = direct_url.get("vcs_info")
    if isinstance(vcs, dict) and vcs.get("commit_id"):
        return str(vcs["commit_id"])
    from urllib.parse import unquote, urlparse

    url = urlparse(str(direct_url.get("url", "")))
    if url.scheme != "file":
        return None
    src = Path(unquote(url.path))
    commit = checkout_commit(src) if src.is_dir() else None
    return f"{commit} (from {src})" if commit else None


@functools.lru_cache(maxsize=1)
def source_commit() -> str | None:
    """The commit of the code this process runs, recorded in results.json: the checkout's when the package is
    one (an editable install; ``+dirty`` with uncommitted changes), else the one pip recorded for the install
    (:func:`installed_commit`), else None. Read once per process, at the first run: the code a long worker
    runs is what it imported then, whatever is committed while it trains."""
    from importlib import metadata

    commit = checkout_commit(Path(__file__).resolve().parents[1])
    if commit is not None:
        return commit
    try:
        record = json.loads(metadata.distribution("sb3-magac").read_text("direct_url.json") or "null")
    except (metadata.PackageNotFoundError, ValueError):  # not installed, or a malformed record: no provenance
        return None
    return installed_commit(record)


@functools.lru_cache(maxsize=1)
def source_diff() -> str | None:
    """The uncommitted changes behind a ``+dirty`` :func:`source_commit` (:func:`checkout_diff` of the checkout
    this package runs from), read once per process with it; a run writes them to ``source.diff``."""
    return checkout_diff(Path(__file__).resolve().parents[1])
