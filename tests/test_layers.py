"""The package's layers point one way: sim -> models -> plan -> policies -> evaluate -> train -> benchmark -> cli.

`sim` (numpy physics) and `models` (torch networks) are independent of each other; `envs` (Gymnasium)
and `policies` sit on `sim`, policies also on `models`. `errors`, `io`, `registry` and `cluster` (Ray on
loopback) are the floor.
"""

import ast
import subprocess
import sys
from pathlib import Path

import aemcarl

ROOT = Path(aemcarl.__file__).parent
LAYERS = {
    "__init__": 0, "errors": 0,
    "io": 1, "registry": 1, "cluster": 1,
    "sim": 2, "models": 2,
    "plan": 3,
    "envs": 4, "policies": 4,
    "evaluate": 5, "deploy": 5,
    "train": 6,
    "benchmark": 7,
    "cli": 8,
}


def _unit(module: str) -> str:
    """The layer unit of `aemcarl.x.y`: its first component (`__init__` for `aemcarl` itself)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _imports(path: Path) -> set[str]:
    """Every `aemcarl...` module a file imports, at any depth (function bodies and TYPE_CHECKING included)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.split(".")[0] == "aemcarl")
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "aemcarl":
            found.add(node.module)
    return found


def _modules() -> list[tuple[str, Path]]:
    return [("aemcarl." + ".".join(p.relative_to(ROOT).with_suffix("").parts), p) for p in ROOT.rglob("*.py")]


def test_every_module_belongs_to_a_layer():
    units = {_unit(name.removesuffix(".__init__")) for name, _ in _modules()}
    assert units <= set(LAYERS), f"modules outside every layer: {sorted(units - set(LAYERS))}"


def test_imports_only_point_down():
    wrong = []
    for name, path in _modules():
        source = _unit(name.removesuffix(".__init__"))
        for target in _imports(path):
            unit = _unit(target)
            if unit != source and LAYERS[unit] >= LAYERS[source]:
                wrong.append(f"{name} imports {target} ({source} {LAYERS[source]} -> {unit} {LAYERS[unit]})")
    assert not wrong, "\n".join(wrong)


def test_the_top_level_facade_names_exist_and_stay_lazy():
    assert aemcarl.Navigator.__name__ == "Navigator" and aemcarl.RobotState.__name__ == "RobotState"
    code = "import sys, aemcarl; print('aemcarl.deploy' in sys.modules, 'torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "False False", out


def test_every_folder_is_a_package():
    folders = {p.parent for p in ROOT.rglob("*.py")}
    missing = [str(f.relative_to(ROOT)) for f in folders if not (f / "__init__.py").is_file()]
    assert not missing, f"folders without __init__.py: {missing}"


def test_models_import_neither_the_simulator_nor_numba():
    code = ("import sys, aemcarl.models, aemcarl.models.aemcarl, aemcarl.models.crowdnav, aemcarl.models.graph, "
            "aemcarl.models.angular; print(sorted(m for m in sys.modules if m.startswith(('aemcarl.sim', 'numba', "
            "'aemcarl.policies'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]", out
