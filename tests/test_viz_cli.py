"""``tulip-qp view``'s picture options refuse bad input at once: one ``error:`` line, exit code 2, no traceback."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tulip_qp.cli import main


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict:
    """A run log that is not one (an npz of other arrays), a plain file, a folder."""
    root = tmp_path_factory.mktemp("view")
    np.savez(root / "other.npz", x=np.arange(3))
    (root / "file").write_text("")
    return {"NOT_A_LOG": str(root / "other.npz"), "FILE": str(root / "file"), "DIR": str(root)}


CASES = {
    "not a run log": (["NOT_A_LOG", "--filmstrip", "DIR/strip.png"], ["NOT_A_LOG", "not a tulip_qp run log"]),
    "--filmstrip unwritable": (["NOT_A_LOG", "--filmstrip", "/proc/strip.png"], ["--filmstrip", "/proc/strip.png"]),
    "--filmstrip under a file": (["NOT_A_LOG", "--filmstrip", "FILE/strip.png"], ["--filmstrip", "FILE/strip.png"]),
    "--filmstrip folder": (["NOT_A_LOG", "--filmstrip", "DIR"], ["--filmstrip", "DIR"]),
    "--filmstrip not png": (["NOT_A_LOG", "--filmstrip", "DIR/strip.jpg"], ["--filmstrip", ".png"]),
    "--screenshot unwritable": (["NOT_A_LOG", "--screenshot", "/proc/s.png"], ["--screenshot", "/proc/s.png"]),
    "--window": (["NOT_A_LOG", "--screenshot", "DIR/s.png", "--window", "1400"], ["--window", "'1400'"]),
    "--window small": (["NOT_A_LOG", "--screenshot", "DIR/s.png", "--window", "20x20"], ["--window", "'20x20'"]),
    "--at": (["NOT_A_LOG", "--screenshot", "DIR/s.png", "--at", "nan"], ["--at", "nan"]),
}


@pytest.mark.parametrize("argv, words", list(CASES.values()), ids=list(CASES))
def test_bad_picture_option_is_one_clear_line(argv, words, files, capsys):
    def real(arg: str) -> str:
        for name, path in files.items():
            arg = arg.replace(name, path)
        return arg

    code = main(["view", *map(real, argv)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert err.startswith("tulip-qp view: error: ")
    for word in words:
        assert real(word) in err, err
    assert not (Path(files["DIR"]) / "strip.png").exists()  # nothing was written (the writability probe is removed)
