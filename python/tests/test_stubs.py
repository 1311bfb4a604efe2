"""The type stubs of the extension (lt3d/_lt3d.pyi) name the same functions, methods and
parameters, in the same order, as the compiled module's own signatures, so editors show what
runs. Properties are checked to exist."""

import ast
import pathlib
import re

import lt3d
from lt3d import _lt3d

STUB = pathlib.Path(lt3d.__file__).with_name("_lt3d.pyi")


def compiled_parameters(fn):
    """Parameter names of a pybind11 function, from the signature line of its docstring."""
    first = fn.__doc__.splitlines()[0]
    inside = first[first.index("(") + 1:first.rindex(") ->")]
    names = [re.split(r"[:=]", part)[0].strip() for part in re.split(r",\s*(?![^\[]*\])", inside)]
    return [n for n in names if n and n != "self"]


def stub_functions(body):
    out, props = {}, set()
    for node in body:
        if isinstance(node, ast.FunctionDef):
            decorators = {getattr(d, "id", None) for d in node.decorator_list}
            if "property" in decorators:
                props.add(node.name)
            else:
                out[node.name] = [a.arg for a in node.args.args if a.arg != "self"]
    return out, props


def test_stub_matches_the_extension():
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    functions, _ = stub_functions(tree.body)
    assert functions, "no function in the stub"
    for name, params in functions.items():
        assert compiled_parameters(getattr(_lt3d, name)) == params, name
    checked_classes = 0
    for node in tree.body:
        if not isinstance(node, ast.ClassDef) or node.name in ("FormatError", "IoError"):
            continue
        owner = getattr(_lt3d, node.name)
        methods, props = stub_functions(node.body)
        for name, params in methods.items():
            if name.startswith("__"):
                assert hasattr(owner, name), (node.name, name)
                continue
            assert compiled_parameters(getattr(owner, name)) == params, (node.name, name)
        for name in props:
            assert isinstance(getattr(owner, name), property), (node.name, name)
        checked_classes += 1
    assert checked_classes == 6  # TrackSet, Sequence, SceneFlowPair, _tapvid, _tapvid3d, _metrics
