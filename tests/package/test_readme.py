"""The README runs as written: every ```python block and every ``brakectl`` command line.

The python blocks run in the order of the README in one namespace, as a reader pasting them
one after another into one interpreter would; a block of ``>>>`` lines is a doctest (its
printed output must match, with ``...`` for elided text). The command lines of the ```sh
blocks run in order too, each as ``python -m brakectl.cli ...`` with exit status 0 expected;
optional parts written in brackets (``[--json]``) are left out. Both run in a temporary
folder holding a copy of ``examples/``, which is what the README's paths name, so nothing is
written into the repository. The ```toml blocks of the README are the shipped example files.

Skipped: the ``study ... --scheduler tcp://10.0.0.5:8786`` line (it needs a dask scheduler at
that address). Slow blocks and lines (a study, a report, time simulations, IPOPT designs) are
marked ``slow``; the blocks after a slow one do not depend on it.
"""

from __future__ import annotations

import doctest
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"

SLOW = ("brakectl.study(", "brakectl.simulate(", "brakectl.closed_loop(", "brakectl.sensitivity(",
        "brakectl.floquet(", "brakectl.hidden_brakes(", "brakectl.load_model(\"examples/big",
        "brakectl.load_model(\"disk_brake100\")", "brakectl.pole_map(fam, np.linspace",
        " report ", " study ", " simulate ", " optimize ", " worst-case ", "big_brake",
        " floquet ", " sensitivity ", "--vary k=", "--vary alpha=", "--vary friction=0.5:1.5:20")
"""A block or line containing one of these is marked slow (measured over ~3 s each)."""

SKIP = {"--scheduler": "needs a dask scheduler at the address it names"}


def _blocks(lang: str) -> list[tuple[int, str]]:
    """``(line number, text)`` of every fenced block of ``lang``, in order."""
    text = README.read_text()
    out = []
    for m in re.finditer(r"^```(\w*)\n(.*?)^```", text, re.S | re.M):
        if m.group(1) == lang:
            out.append((text[: m.start()].count("\n") + 1, m.group(2)))
    return out


def _commands() -> list[tuple[int, str]]:
    out = []
    for line0, body in _blocks("sh"):
        body = body.replace("\\\n", " ")
        for k, line in enumerate(body.splitlines()):
            line = line.split("#")[0].strip()
            if line.startswith("brakectl "):
                out.append((line0 + 1 + k, re.sub(r"\s*\[[^\]]*\]", "", line)))
    return out


def _param(line: int, text: str, what: str):
    marks = []
    if any(s in text for s in SLOW):
        marks.append(pytest.mark.slow)
    for s, why in SKIP.items():
        if s in text:
            marks.append(pytest.mark.skip(reason=why))
    args = (line, text) if what == "python" else (text,)
    return pytest.param(*args, id=f"{what}-line{line}", marks=marks)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A temporary working folder with ``examples/`` copied in; the cwd while the module runs."""
    tmp = tmp_path_factory.mktemp("readme")
    shutil.copytree(ROOT / "examples", tmp / "examples")
    old = os.getcwd()
    os.chdir(tmp)
    yield tmp
    os.chdir(old)


NAMESPACE: dict = {"__name__": "__readme__"}


def _close_figures():
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


def test_every_python_block_is_found():
    # thirteen when issue 17 was written; the fences are counted independently here
    fences = README.read_text().count("\n```python\n")
    assert len(_blocks("python")) == fences >= 13


@pytest.mark.parametrize(("line", "code"), [_param(n, c, "python") for n, c in _blocks("python")])
def test_python_block(line, code, folder):
    try:
        if code.lstrip().startswith(">>>"):
            test = doctest.DocTestParser().get_doctest(code, NAMESPACE, "README", "README.md", 0)
            runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS
                                           | doctest.NORMALIZE_WHITESPACE)
            runner.run(test, clear_globs=False)
            assert runner.failures == 0, "a doctest of the README printed something else"
        else:
            exec(compile("\n" * line + code, "README.md", "exec"), NAMESPACE)  # README lines
    finally:
        _close_figures()


@pytest.mark.parametrize("line", [_param(n, c, "sh") for n, c in _commands()])
def test_command_line(line, folder):
    args = shlex.split(line)[1:]
    proc = subprocess.run([sys.executable, "-m", "brakectl.cli", *args], cwd=folder,
                          capture_output=True, text=True, timeout=900,
                          env=dict(os.environ, MPLBACKEND="Agg"))
    assert proc.returncode == 0, (line, proc.stderr.strip().splitlines()[-1:])


def test_toml_blocks_are_the_example_files():
    shipped = {p.read_text() for p in (ROOT / "examples").glob("*.toml")}
    blocks = _blocks("toml")
    assert len(blocks) == 3  # parameter, scatter and controller file
    for line, text in blocks:
        assert text in shipped, f"README.md:{line}: not the text of an examples/*.toml file"
