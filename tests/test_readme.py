"""The README's Python snippets run as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_snippets_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has Python examples"
    for code in blocks:
        namespace = {}
        exec(compile(code, str(README), "exec"), namespace)
        assert "result" in namespace and len(namespace["result"].t) == 201
