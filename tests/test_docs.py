"""Every ``python`` code block of the tutorials runs, in order, as written."""
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"
TUTORIALS = ["getting-started.md", "tether.md", "pseudospectral.md", "solvers.md", "comparison.md", "refinement.md",
             "transcriptions.md", "sweeps.md", "performance.md"]


def code_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.DOTALL)


def run_blocks(path: Path, tmp_path, monkeypatch) -> None:
    """Run the page's python blocks in order, in one namespace, from a scratch folder."""
    monkeypatch.chdir(tmp_path)
    blocks = code_blocks(path)
    assert blocks, f"{path.name} has no python code blocks"
    namespace: dict = {}
    for i, block in enumerate(blocks):
        exec(compile(block, f"{path.name}[block {i}]", "exec"), namespace)  # noqa: S102


@pytest.mark.parametrize("name", TUTORIALS)
def test_tutorial_runs(name, tmp_path, monkeypatch):
    run_blocks(DOCS / name, tmp_path, monkeypatch)


def test_readme_example_runs(tmp_path, monkeypatch):
    run_blocks(DOCS.parent / "README.md", tmp_path, monkeypatch)
