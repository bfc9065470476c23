"""Execute lesson notebooks in place and store their outputs, as strict nbval expects them.

    .venv/bin/python tools/store_outputs.py notebooks/03_the_update_rule.ipynb [...]
    .venv/bin/python tools/store_outputs.py            # every notebook under notebooks/

Outputs are stored without widget state (model ids are random) and without the timing
metadata nbconvert adds to every cell, so a re-run changes a file only where an output did.
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
from nbconvert.preprocessors import ExecutePreprocessor

ROOT = Path(__file__).resolve().parents[1]


def _coalesced(outputs: list) -> list:
    """Consecutive prints to the same stream as one output: how the kernel chunks them depends
    on timing, and nbval joins them anyway, so a re-run then changes nothing."""
    joined: list = []
    for output in outputs:
        last = joined[-1] if joined else None
        if (
            output.output_type == "stream"
            and last is not None
            and last.output_type == "stream"
            and last.name == output.name
        ):
            last.text = "".join(last.text) + "".join(output.text)
        else:
            joined.append(output)
    return joined


def store(path: Path) -> None:
    notebook = nbformat.read(path, as_version=4)
    runner = ExecutePreprocessor(timeout=600, kernel_name="python3", store_widget_state=False)
    runner.preprocess(notebook, {"metadata": {"path": str(path.parent)}})
    for cell in notebook.cells:
        cell.metadata.pop("execution", None)
        if cell.cell_type == "code":
            cell.outputs = _coalesced(cell.outputs)
    notebook.metadata.pop("widgets", None)
    # The kernel adds its version details; keep only what every lesson has always said.
    notebook.metadata["language_info"] = {"name": "python"}
    nbformat.write(notebook, path)
    print(f"stored {path.relative_to(ROOT)}")


def main(arguments: list[str]) -> None:
    paths = [Path(a).resolve() for a in arguments] or sorted(
        p for p in (ROOT / "notebooks").rglob("*.ipynb") if ".ipynb_checkpoints" not in p.parts
    )
    for path in paths:
        store(path)


if __name__ == "__main__":
    main(sys.argv[1:])
