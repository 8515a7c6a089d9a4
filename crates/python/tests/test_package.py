"""The package's public names: `__all__`, and the native module kept private."""

import softgrasp


def test_all_lists_every_public_name_and_nothing_else():
    public = {name for name in dir(softgrasp) if not name.startswith("_")}
    assert sorted(softgrasp.__all__) == sorted(public)
    assert len(set(softgrasp.__all__)) == len(softgrasp.__all__)
    star = {}
    exec("from softgrasp import *", star)
    assert set(star) - {"__builtins__"} == set(softgrasp.__all__)


def test_the_native_module_is_private():
    assert not hasattr(softgrasp, "softgrasp")
    assert softgrasp._softgrasp.__name__ == "softgrasp._softgrasp"
    # Classes and errors present themselves as the package's.
    for name in softgrasp.__all__:
        obj = getattr(softgrasp, name)
        if isinstance(obj, type):
            assert obj.__module__ == "softgrasp", (name, obj.__module__)
    assert isinstance(softgrasp.__version__, str) and softgrasp.__version__
