"""axe-core, the accessibility checker, fetched once from the npm registry and injected into
a page by the browser tests (no npm needed: the tarball is read with Python).

The file is cached under the repository's ``.venv/`` folder, which git ignores, and checked
against the registry's published sha512 before it is used.
"""

from __future__ import annotations

import base64
import hashlib
import io
import tarfile
import urllib.request
from pathlib import Path

from playwright.sync_api import Page

VERSION = "4.14.1"
TARBALL = f"https://registry.npmjs.org/axe-core/-/axe-core-{VERSION}.tgz"
#: The registry's ``dist.integrity`` of that tarball.
INTEGRITY = (
    "sha512-FHfa+lmNjQZfJz1q8wKqIDwC6DExcHt/pkjNQb09a3NPjCKg2rhu5qb2S4r76ASyFNNtuFooJpZe37"
    "OgudVGtQ=="
)
CACHE = Path(__file__).resolve().parents[2] / ".venv" / f"axe-core-{VERSION}" / "axe.min.js"

# Run axe on the elements matching the selector only; resolve to the violations.
_RUN = """async (selector) => {
    const result = await window.axe.run(
        {include: Array.from(document.querySelectorAll(selector))},
        {resultTypes: ['violations']});
    return result.violations.map((v) => ({
        id: v.id, impact: v.impact, help: v.help,
        nodes: v.nodes.map((n) => ({target: n.target.join(' '), summary: n.failureSummary})),
    }));
}"""


def script() -> str:
    """The text of ``axe.min.js`` (downloaded and checked the first time)."""
    if not CACHE.exists():
        with urllib.request.urlopen(TARBALL, timeout=60) as response:
            data = response.read()
        digest = base64.b64encode(hashlib.sha512(data).digest()).decode()
        if f"sha512-{digest}" != INTEGRITY:
            raise RuntimeError(f"{TARBALL} does not match its published sha512")
        with tarfile.open(fileobj=io.BytesIO(data)) as archive:
            text = archive.extractfile("package/axe.min.js").read()
        CACHE.parent.mkdir(parents=True, exist_ok=True)
        CACHE.write_bytes(text)
    return CACHE.read_text(encoding="utf-8")


def violations(page: Page, selector: str) -> list[dict]:
    """axe's violations inside the elements matching ``selector`` (each with its impact)."""
    if not page.evaluate("() => Boolean(window.axe)"):
        page.add_script_tag(content=script())
    return page.evaluate(_RUN, selector)


def report(found: list[dict]) -> str:
    """The violations as lines a person can act on."""
    lines = []
    for violation in found:
        lines.append(f"{violation['impact']}: {violation['id']}: {violation['help']}")
        lines.extend(f"    {node['target']}: {node['summary']}" for node in violation["nodes"])
    return "\n".join(lines)
