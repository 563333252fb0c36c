"""MkDocs hook: API reference pages for the modules that import, made at build time.

refagent, conformance and sim change while the site is built, so their API pages are
not committed: at each build this hook imports every package of the three (and, for a
package without `__all__`, each of its public modules), writes a mkdocstrings page for
what imports, and lists on api/index.md what it left out and why. A half-written module
therefore drops out of the site instead of failing the build.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
import traceback
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import File, Files
from mkdocs.structure.pages import Page

__all__ = [
    "ROOTS",
    "ApiPage",
    "discover",
    "link_clauses",
    "on_config",
    "on_files",
    "on_page_content",
]

ROOTS = ("refagent", "conformance", "sim")
"""The top-level packages documented, in nav order."""

_SECTION = "API reference"


@dataclass
class ApiPage:
    """One API page: a package, and the modules rendered on it."""

    package: str
    modules: list[str] = field(default_factory=list)
    left_out: dict[str, str] = field(default_factory=dict)  # module -> why

    @property
    def uri(self) -> str:
        return f"api/{self.package}.md"

    def markdown(self) -> str:
        lines = [f"# `{self.package}`\n"]
        for module in self.modules:
            lines.append(f"::: {module}\n")
        for module, why in self.left_out.items():
            lines.append(f'!!! warning "`{module}` is left out"\n    It did not import: `{why}`\n')
        return "\n".join(lines)


def _try_import(name: str) -> tuple[ModuleType | None, str]:
    try:
        return importlib.import_module(name), ""
    except (Exception, SystemExit) as exc:  # any failure of a half-written module
        last = traceback.format_exception_only(type(exc), exc)[-1].strip()
        return None, last.replace("`", "'")


def discover(roots: Sequence[str] = ROOTS) -> tuple[list[ApiPage], dict[str, str]]:
    """The pages to build, and the packages left out entirely (name -> error)."""
    pages: list[ApiPage] = []
    failed: dict[str, str] = {}
    for root in roots:
        packages = [root]
        while packages:  # breadth-first over subpackages, importing each only once
            package = packages.pop(0)
            pkg, error = _try_import(package)
            if pkg is None:
                failed[package] = error
                continue
            packages += sorted(
                f"{package}.{info.name}"
                for info in pkgutil.iter_modules(pkg.__path__)
                if info.ispkg and not info.name.startswith("_")
            )
            page = ApiPage(package)
            if getattr(pkg, "__all__", None):
                page.modules.append(package)
            else:
                for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda i: i.name):
                    if info.ispkg or info.name.startswith("_"):
                        continue
                    name = f"{package}.{info.name}"
                    mod, error = _try_import(name)
                    if mod is None:
                        page.left_out[name] = error
                    else:
                        page.modules.append(name)
            if page.modules:
                pages.append(page)
            else:
                failed[package] = "nothing to document: no __all__ and no module that imports"
    return pages, failed


def _index(pages: list[ApiPage], failed: dict[str, str]) -> str:
    lines = [
        "# API reference\n",
        "These pages are rendered by mkdocstrings from the docstrings of the code as it is "
        "when the site is built. A package with `__all__` is documented through its public "
        "names; one without it, module by module. refagent's protocol core is stable; the "
        "robot brain, the conformance suite and the simulator are still being built, so "
        "their pages change from build to build.\n",
        "| page | modules |",
        "| --- | --- |",
    ]
    for page in pages:
        modules = ", ".join(f"`{m}`" for m in page.modules)
        lines.append(f"| [`{page.package}`]({page.package}.md) | {modules} |")
    left = [(m, why) for p in pages for m, why in p.left_out.items()] + list(failed.items())
    if left:
        lines.append("\nLeft out of this build because they did not import:\n")
        lines += [f"- `{name}`: `{why}`" for name, why in left]
    else:
        lines.append("\nEvery package and module imported at this build; none is left out.")
    return "\n".join(lines) + "\n"


_state: dict[str, Any] = {}


def on_config(config: MkDocsConfig) -> MkDocsConfig:
    """Find the importable modules and list their pages under the API section of nav."""
    pages, failed = discover()
    _state["pages"], _state["failed"] = pages, failed
    for entry in config.nav or []:
        if isinstance(entry, dict) and _SECTION in entry:
            entry[_SECTION] = ["api/index.md"] + [{p.package: p.uri} for p in pages]
    return config


def on_files(files: Files, config: MkDocsConfig) -> Files:
    """Add the generated API pages to the site."""
    pages: list[ApiPage] = _state["pages"]
    files.append(File.generated(config, "api/index.md", content=_index(pages, _state["failed"])))
    for page in pages:
        files.append(File.generated(config, page.uri, content=page.markdown()))
    return files


_CLAUSE_RE = re.compile(r"\b(?:MSG|KB|AG|LM|LX|CR|GR|CV|GS|PORT)-\d+\b")
_TAG_RE = re.compile(r"(<[^>]+>)")
_NO_LINK = {"a", "code", "pre", "h1", "h2", "h3", "h4", "h5", "h6"}


def link_clauses(html: str, root: str) -> str:
    """Link every clause ID in the text of a rendered page to its anchor in the
    protocol reference; `root` is the relative URL of the site root from the page.
    Text inside links, code and headings is left alone."""
    parts = _TAG_RE.split(html)
    inside: list[str] = []
    for i, part in enumerate(parts):
        if i % 2:  # a tag
            name = part.strip("</>").split()[0].lower() if part.strip("</>") else ""
            if name in _NO_LINK:
                if part.startswith("</"):
                    if name in inside:
                        inside.remove(name)
                elif not part.endswith("/>"):
                    inside.append(name)
        elif not inside:
            parts[i] = _CLAUSE_RE.sub(
                lambda m: (
                    f'<a href="{root}reference/'
                    f'{"port" if m.group(0).startswith("PORT-") else "protocol"}/#{m.group(0)}">'
                    f"{m.group(0)}</a>"
                ),
                part,
            )
    return "".join(parts)


def on_page_content(html: str, page: Page, config: MkDocsConfig, files: Files) -> str:
    """In the API pages, turn the clause IDs that docstrings cite into links."""
    if not page.file.src_uri.startswith("api/") or page.file.src_uri == "api/index.md":
        return html
    depth = page.url.rstrip("/").count("/") + 1 if page.url else 0
    return link_clauses(html, "../" * depth)
