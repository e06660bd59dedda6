"""The README's Python example runs and prints what it says."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_example():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks, "no python block in README.md"
    scope: dict = {}
    exec(compile(blocks[0], str(README), "exec"), scope)
    x, y, depth = (float(v) for v in scope["xyd"][0])
    assert (round(x, 1), round(y, 1), round(depth, 4)) == (1126.3, 446.5, 0.8163)
