"""The layers of the package, as the tree shows them: nothing imports a higher layer.

base (version, interrupt, progress, background) < io < model < ocp < studies < plots, cli, the package
"""

import ast
import json
import tomllib

import pytest

from .conftest import ROOT, run_cli

PACKAGE = ROOT / "src" / "foilopt"
LAYERS = {"version": 0, "interrupt": 0, "progress": 0, "background": 0, "io": 1, "model": 2, "ocp": 3, "studies": 4, "plots": 5,
          "cli": 5, "__init__": 5}  # fmt: skip


def layer_of(module: str) -> int:
    parts = module.split(".")
    return LAYERS[parts[1] if len(parts) > 1 else "__init__"]


def imports(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("foilopt"):
            if node.module == "foilopt":  # from foilopt import interrupt: the submodules themselves
                yield from (f"foilopt.{a.name}" for a in node.names)
            else:
                yield node.module
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names if a.name.startswith("foilopt"))


def test_no_module_imports_a_higher_layer():
    bad = []
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        module = ".".join(rel.parts)
        own = layer_of(module) if path.name != "__init__.py" or path.parent != PACKAGE else 5
        for target in imports(path):
            if target == "foilopt" and own < 5:
                bad.append(f"{module} imports the package itself")
            elif target != "foilopt" and layer_of(target) > own:
                bad.append(f"{module} imports {target}")
    assert not bad, bad


def test_json_schema_accepts_the_shipped_files_and_rejects_bad_values():
    jsonschema = pytest.importorskip("jsonschema", reason="the test extras install jsonschema")
    proc = run_cli("schema")
    assert proc.returncode == 0
    schema = json.loads(proc.stdout)
    jsonschema.Draft202012Validator.check_schema(schema)
    for f in sorted((ROOT / "problems").glob("*.toml")):
        jsonschema.validate(tomllib.loads(f.read_text()), schema)
    for bad in ({"flow": {"speed": -1}}, {"flow": {"sped": 1}}, {"motion": {"kinematics": "wiggle"}},
                {"model": {"samples": 402}}, {"solver": {"degree": 2.5}}):  # fmt: skip
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(bad, schema)


def test_the_cli_and_the_package_load_no_numerical_stack_until_a_command_needs_it():
    """``foilopt --help`` took 5 s on a loaded machine, the package's eager imports of CasADi,
    SciPy and pandas; now the public names load on first use (a subpackage's modules are imported
    by name: ``import foilopt.ocp.solve``)."""
    import subprocess
    import sys

    heavy = ("casadi", "scipy", "pandas", "matplotlib")
    code = (f"import sys, foilopt, foilopt.cli; print(*[m for m in {heavy!r} if m in sys.modules]); "
            "from foilopt import optimize, pareto, profile_study, ModelError; import foilopt.model.kinematics as k; "
            "print(optimize.__module__, profile_study.__name__, ModelError is k.ModelError, "
            "all(hasattr(foilopt, n) for n in foilopt.__all__))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.splitlines()
    assert out == ["", "foilopt.ocp.solve run_profile_study True True"]
    help_out = subprocess.run([sys.executable, "-c", "import sys; sys.argv = ['foilopt', '--help']\n"
                               "import foilopt.cli\ntry:\n    foilopt.cli.main()\nexcept SystemExit:\n    pass\n"
                               f"print(*[m for m in {heavy!r} if m in sys.modules])"],
                              capture_output=True, text=True, check=True).stdout.splitlines()  # fmt: skip
    assert help_out[0].startswith("usage: foilopt") and help_out[-1] == ""
    assert run_cli("check", str(ROOT / "problems" / "paper-st04.toml")).returncode == 0
