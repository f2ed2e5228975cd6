"""Atomic writes: an output appears whole or not at all, and a killed write leaves nothing
behind once the output is written again."""

import os

from topgrasp import io


def test_a_killed_writes_temporary_file_goes_when_the_output_is_written_again(tmp_path):
    stale = tmp_path / ".templates_mug.png.uvppq2be.png"  # what a SIGKILL mid-write leaves
    stale.write_bytes(b"half")
    other = tmp_path / ".templates_cup.png.abcdefgh.png"  # another output's: not ours
    other.write_bytes(b"half")
    io.write_text(tmp_path / "templates_mug.png", "whole")
    assert (tmp_path / "templates_mug.png").read_text() == "whole"
    assert not stale.exists() and other.exists()
    assert sorted(os.listdir(tmp_path)) == [other.name, "templates_mug.png"]
