"""Optional packages load on demand; a missing one is a one-line error naming the extra."""

from __future__ import annotations

import json

import pytest

from descriptors.common.extras import MissingExtraError, require


def test_present_module_is_returned():
    assert require("json", "experiments", "nothing") is json


def test_missing_module_names_the_extra():
    with pytest.raises(MissingExtraError) as err:
        require("no_such_module_xyz.sub", "experiments", "the 3-D view")
    msg = str(err.value)
    assert "\n" not in msg and "the 3-D view" in msg and "bundledna[experiments]" in msg
    assert isinstance(err.value, ModuleNotFoundError)
