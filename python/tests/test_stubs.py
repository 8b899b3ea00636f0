"""The type stubs and the methods come from the function table: the checked-in stub
file is what the table makes, and every table entry is a method with its docstring and
real signature."""

import inspect
from pathlib import Path

import udq
from udq import _stubs

SOURCE_STUB = Path(__file__).resolve().parents[1] / "udq" / "__init__.pyi"


def test_stub_file_is_generated_from_the_table():
    assert SOURCE_STUB.read_text() == _stubs.render(), (
        "python/udq/__init__.pyi is stale: run `python -m udq._stubs > python/udq/__init__.pyi`"
    )


def test_every_function_is_a_method_with_its_signature_and_doc():
    for spec in udq.FUNCTIONS:
        method = getattr(udq.Arm, spec["name"])
        params = list(inspect.signature(method).parameters)
        assert params == ["self", *spec["inputs"], "threads"]
        assert method.__doc__.startswith(spec["doc"])
        for o in spec["outputs"]:
            assert o["name"] in method.__doc__
        assert f"def {spec['name']}(self" in SOURCE_STUB.read_text()
    names = [s["name"] for s in udq.FUNCTIONS]
    assert len(names) == len(set(names)) and "rnea" in names and "aba_derivatives" in names
