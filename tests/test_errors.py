"""The messages of drakevia's errors: the value shown (``short_repr``) stays short whatever it is, and a
path keeps the end that names its file."""

from __future__ import annotations

import os
import time
from pathlib import Path, PurePosixPath

from drakevia.errors import InputError, short_repr

DEEP = "/tmp/" + "d" * 150  # a deep temporary folder: longer than a whole message's value


def test_a_long_path_keeps_its_file_name():
    shown = short_repr(Path(DEEP) / "o" / "1-a.json")
    assert shown.endswith("/o/1-a.json'") and shown.startswith("'...") and len(shown) == 80, shown


def test_a_short_path_is_shown_whole_as_its_text():
    assert short_repr(Path("/tmp/out/1-a.json")) == "'/tmp/out/1-a.json'"
    assert short_repr(PurePosixPath("a b/c's.json")) == repr("a b/c's.json")


def test_the_error_of_a_path_names_the_file():
    message = str(InputError("--out", Path(DEEP) / "plan.json", "a file path (this is a folder)"))
    assert "plan.json' is invalid" in message and len(message) < 150, message


def test_any_path_like_value_is_a_path():
    class Where(os.PathLike):
        def __fspath__(self) -> str:
            return DEEP + "/report.sim.json"

    class Raw(os.PathLike):
        def __fspath__(self) -> bytes:
            return os.fsencode(DEEP + "/raw.json")

    assert short_repr(Where()).endswith("/report.sim.json'")
    assert short_repr(Raw()).endswith("/raw.json'")


def test_the_final_component_is_whole_when_it_fits():
    for limit in (20, 40, 80):
        name = "n" * (limit - 7) + ".j"  # "'..." + name + "'": limit characters exactly
        shown = short_repr(Path(DEEP) / name, limit)
        assert shown == "'..." + name + "'", (limit, shown)


def test_escapes_in_a_path_count_in_the_limit():
    for tail in ("\\" * 200 + "f.json", "'" * 100 + '"' * 100, "\x1b" * 100 + "é.json"):
        shown = short_repr(Path(DEEP + "/" + tail))
        assert len(shown) <= 80 and shown.startswith(("'...", '"...')), shown


def test_a_huge_path_is_not_repr_d_whole():
    start = time.monotonic()
    shown = short_repr(Path("/" + "x" * 50_000_000 + "/end.json"))
    assert shown.endswith("/end.json'") and len(shown) == 80
    assert time.monotonic() - start < 10.0  # milliseconds; a loaded machine is slow, a full repr never ends


def test_other_values_keep_their_head():
    """A value that is not a path (a name, a list) is cut at its end, as before."""
    assert short_repr("a" * 200) == "'" + "a" * 76 + "..."
    assert short_repr([Path("/x")]) == "[PosixPath('/x')]"
    recursive: list = []
    recursive.append(recursive)
    assert short_repr(recursive).startswith("[[[[") and len(short_repr(recursive)) == 80
    bomb: list = ["x"] * 9
    for _ in range(9):
        bomb = [bomb] * 9  # 9^10 leaves: the full repr needs tens of gigabytes
    start = time.monotonic()
    assert short_repr(bomb).startswith("[[[[") and time.monotonic() - start < 10.0
