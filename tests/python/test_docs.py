"""docs/python.md's code blocks run, in order, as one script."""

import contextlib
import io
import os
import re

DOC = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "python.md")


def test_the_python_page_runs():
    with open(DOC) as f:
        blocks = re.findall(r"```python\n(.*?)```", f.read(), re.S)
    assert len(blocks) >= 4
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile("\n".join(blocks), DOC, "exec"), {})
    text = out.getvalue()
    assert "[2 3] table" in text
    assert "[[1, 1, 1, 0, 0, 0], [0, 0, 0, 1, 1, 1]]" in text
