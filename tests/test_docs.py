"""Every ``python`` code block of the tutorials runs, in order, as written."""
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"
TUTORIALS = ["getting-started.md", "tether.md", "pseudospectral.md", "solvers.md", "comparison.md"]


def code_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S)


@pytest.mark.parametrize("name", TUTORIALS)
def test_tutorial_runs(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocks = code_blocks(DOCS / name)
    assert blocks, f"{name} has no python code blocks"
    namespace: dict = {}
    for i, block in enumerate(blocks):
        exec(compile(block, f"{name}[block {i}]", "exec"), namespace)  # noqa: S102
