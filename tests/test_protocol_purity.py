"""protocols/ imports only numpy and the standard library, never the simulator, and uses no global RNG."""

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "protocols"
FILES = sorted(ROOT.rglob("*.py"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_only_numpy_and_the_standard_library(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots = [a.name.split(".")[0] for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: inside protocols
                continue
            if node.module == "syncsbc.protocols" or node.module.startswith("syncsbc.protocols."):
                continue  # protocols under its installed name, as the examples (user code) must write it
            roots = [node.module.split(".")[0]]
        else:
            continue
        for root in roots:
            assert root == "numpy" or root in sys.stdlib_module_names, f"{path.name} imports {root}"
            assert root != "random", f"{path.name} imports the global random module"
    text = path.read_text()
    assert "np.random" not in text and "numpy.random" not in text, f"{path.name} uses numpy's RNG"
    assert "time.time" not in text and "datetime" not in text, f"{path.name} reads the wall clock"


def test_installed_name_is_the_same_package():
    import syncsbc.protocols as a

    assert Path(a.__file__).resolve().parent == ROOT
