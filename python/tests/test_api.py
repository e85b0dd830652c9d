"""The stubs (rust_mpc.pyi, shipped in the wheel with py.typed) name every public name of the
module and of its classes, and every one of them has a docstring at run time."""

import ast
import inspect
import pathlib

import rust_mpc

STUB = pathlib.Path(rust_mpc.__file__).with_name("__init__.pyi")


def stub_tree():
    assert STUB.exists(), "the wheel must ship the stubs"
    assert STUB.with_name("py.typed").exists(), "the wheel must ship py.typed"
    return ast.parse(STUB.read_text())


def public(obj):
    return {n for n in dir(obj) if not n.startswith("_")}


def test_every_public_name_is_in_the_stubs_with_a_docstring():
    tree = stub_tree()
    top = {n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    top |= {t.id for n in tree.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
    for name in public(rust_mpc):
        if inspect.ismodule(getattr(rust_mpc, name)):
            continue
        assert name in top, f"rust_mpc.{name} is missing from the stubs"
        obj = getattr(rust_mpc, name)
        if callable(obj):
            assert (obj.__doc__ or "").strip(), f"rust_mpc.{name} has no docstring"


def test_every_public_method_and_property_is_in_the_stubs_with_a_docstring():
    classes = {n.name: n for n in stub_tree().body if isinstance(n, ast.ClassDef)}
    for cls in (rust_mpc.Controller, rust_mpc.UrdfModel, rust_mpc.Plan):
        stubbed = {n.name for n in classes[cls.__name__].body if isinstance(n, ast.FunctionDef)}
        for name in public(cls):
            assert name in stubbed, f"{cls.__name__}.{name} is missing from the stubs"
            assert (getattr(cls, name).__doc__ or "").strip(), f"{cls.__name__}.{name} has no docstring"
    for cls in (rust_mpc.ParameterError, rust_mpc.MpcError, rust_mpc.UpdateError, rust_mpc.PanicError, rust_mpc.TrajectoryError):
        assert cls.__name__ in classes and (cls.__doc__ or "").strip()


def test_the_exception_hierarchy():
    assert issubclass(rust_mpc.ParameterError, ValueError)
    assert issubclass(rust_mpc.MpcError, RuntimeError)
    assert issubclass(rust_mpc.UpdateError, rust_mpc.MpcError)
    assert issubclass(rust_mpc.PanicError, rust_mpc.MpcError)
    assert issubclass(rust_mpc.TrajectoryError, ValueError)


def test_an_unreadable_yaml_file_is_a_parameter_error(tmp_path):
    import pytest

    with pytest.raises(rust_mpc.ParameterError) as e:
        rust_mpc.Controller.from_yaml(tmp_path / "missing.yaml")
    assert e.value.parameter == "<file>"
