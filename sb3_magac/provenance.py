"""Provenance: the commit (and uncommitted changes) of the code a run trains with, for its ``results.json``
and ``source.diff``."""

from __future__ import annotations

import functools
import json
from collections.abc import Sequence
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
    def of(cls, root: Path, dirs: Sequence[str] = _SOURCE_DIRS) -> _PackageGit | None:
        """Raises ``OSError`` / ``SubprocessError`` as git does (no git, a hung call)."""
        git = cls(root, [d for d in dirs if (root / d).is_dir()])
        if not git.paths or git("ls-files", "--error-unmatch", "--", f"{git.paths[0]}/__init__.py").returncode != 0:
            return None
        return git


def checkout_commit(root: Path, dirs: Sequence[str] = _SOURCE_DIRS) -> str | None:
    """``git rev-parse --short HEAD`` of the checkout that tracks the package's folders (``dirs``) under
    ``root``, with ``+dirty`` when they have uncommitted changes; None when git does not track them there (a
    wheel unpacked into a venv that lies inside some other checkout is not that checkout's code)."""
    import subprocess

    try:
        if (git := _PackageGit.of(root, dirs)) is None:
            return None
        head = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--", *git.paths).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    commit = head.stdout.strip() if head.returncode == 0 else ""
    return (commit + ("+dirty" if dirty else "")) or None


def checkout_diff(root: Path, dirs: Sequence[str] = _SOURCE_DIRS) -> str | None:
    """What ``+dirty`` stands for: the uncommitted changes to the package's folders (``dirs``) under ``root``
    as one patch (``git diff HEAD``, then each untracked file as a new file), so a run of uncommitted code can
    be replayed with ``git apply`` on its commit. None when there are none or git does not track the folders
    there."""
    import subprocess

    try:
        if (git := _PackageGit.of(root, dirs)) is None:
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


def running_dirs() -> dict[str, Path]:
    """Where this process imports each of the package's folders from (setup.cfg's ``package_dir``):
    ``sb3_magac`` is this file's folder; ``sb3_magac.wrappers`` and ``sb3_magac.zoo`` are found as Python
    would import them, which for an editable install is its finder's mapping. A ``PYTHONPATH`` entry that
    holds another checkout's ``sb3_magac`` replaces that folder only: the editable finder still maps the
    other two to the installed checkout, so one process can run two checkouts' code."""
    import importlib.util

    here = Path(__file__).resolve().parent
    dirs = {"sb3_magac": here}
    for sub in _SOURCE_DIRS[1:]:
        spec = importlib.util.find_spec(f"sb3_magac.{sub}")
        if spec is not None and spec.submodule_search_locations:
            dirs[sub] = Path(next(iter(spec.submodule_search_locations))).resolve()
    return dirs


def split_checkouts(dirs: dict[str, Path]) -> dict[Path, list[str]]:
    """The checkouts the package's folders ``dirs`` (:func:`running_dirs`) come from, each with the folders it
    gives, ``sb3_magac``'s first; one entry when they are one checkout's (``<root>/<folder>``) or one
    install's (``<site-packages>/sb3_magac/<sub>``)."""
    pkg = dirs["sb3_magac"]
    roots: dict[Path, list[str]] = {pkg.parent: ["sb3_magac"]}
    for sub, where in dirs.items():
        if sub != "sb3_magac":
            own = where in (pkg.parent / sub, pkg / sub)  # beside sb3_magac in a checkout, or inside it installed
            roots.setdefault(pkg.parent if own else where.parent, []).append(sub if own else where.name)
    return roots


def split_commit(roots: dict[Path, list[str]]) -> str:
    """The commit of code run from several checkouts (:func:`split_checkouts`): the first checkout's
    commit, then each other's as ``+ <folders> <commit> (from <root>)`` (``unknown`` where git does not
    track them), so a record never names one commit for code that came from two."""
    (first, first_dirs), *others = roots.items()
    parts = [checkout_commit(first, first_dirs) or "unknown"]
    parts += [f"+ {', '.join(d)} {checkout_commit(root, d) or 'unknown'} (from {root})" for root, d in others]
    return " ".join(parts)


@functools.lru_cache(maxsize=1)
def _running_checkouts() -> dict[Path, list[str]]:
    """:func:`split_checkouts` of this process's :func:`running_dirs`, read once for the commit and the diff."""
    return split_checkouts(running_dirs())


@functools.lru_cache(maxsize=1)
def source_commit() -> str | None:
    """The commit of the code this process runs, recorded in results.json: the checkout's when the package is
    one (an editable install; ``+dirty`` with uncommitted changes; :func:`split_commit` when its folders come
    from more than one checkout), else the one pip recorded for the install (:func:`installed_commit`), else
    None. Read once per process, at the first run: the code a long worker runs is what it imported then,
    whatever is committed while it trains."""
    from importlib import metadata

    roots = _running_checkouts()
    if len(roots) > 1:
        return split_commit(roots)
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
    """The uncommitted changes behind a ``+dirty`` :func:`source_commit` (:func:`checkout_diff` of each
    checkout this package runs from, the patches one after the other), read once per process with it; a run
    writes them to ``source.diff``."""
    roots = _running_checkouts()
    patches = [(root, dirs, checkout_diff(root, dirs)) for root, dirs in roots.items()]
    if len(roots) == 1:
        return patches[0][2]
    # code from several checkouts: each patch under a line naming its checkout (git apply skips such lines)
    return "".join(f"# {root}: {', '.join(dirs)}\n{patch}" for root, dirs, patch in patches if patch) or None
