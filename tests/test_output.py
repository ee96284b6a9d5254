"""Output files: checked before any work, written whole or not at all, nothing left on failure."""

from __future__ import annotations

import os

import pytest

import nodalgraph as ng
from nodalgraph.output import output_path, written_atomically


def test_output_path_checks_without_creating(tmp_path):
    path = output_path(tmp_path / "new" / "deeper" / "x.png", [".png"], "f")
    assert path == tmp_path / "new" / "deeper" / "x.png"
    assert not (tmp_path / "new").exists()  # folders come only with the write


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda tmp: tmp, "path .* is a folder; give a file name in it ending in .png"),
        (lambda tmp: tmp / "picture", "must end in one of .* got 'no suffix'"),
        (lambda tmp: tmp / "picture.stl", "must end in one of .* got '.stl'"),
        (lambda tmp: tmp / "a_file" / "x.png", "a_file' is a file, not a folder"),
        (lambda tmp: tmp / "a_file" / "deeper" / "x.png", "a_file' is a file, not a folder"),
        (lambda tmp: None, "path must be a str or os.PathLike .* got NoneType"),
        (lambda tmp: b"x.png", "path must be a str or os.PathLike .* got bytes"),
        (lambda tmp: 3, "path must be a str or os.PathLike .* got int"),
        (lambda tmp: "", "path must name a file ending in .png .* got ''"),
        (lambda tmp: "   ", "path must name a file ending in .png"),
        (lambda tmp: "x\0.png", "no NUL character"),
        (lambda tmp: tmp / ("x" * 300 + ".png"), "cannot write .*File name too long"),
        (lambda tmp: tmp / ("x" * 300) / "x.png", "cannot write .*File name too long"),
    ],
)
def test_output_path_refuses_what_cannot_be_written(tmp_path, make, match):
    (tmp_path / "a_file").write_text("")
    with pytest.raises(ng.RenderError, match=match):
        output_path(make(tmp_path), [".png"], "f")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_output_path_refuses_a_folder_without_write_permission(tmp_path, monkeypatch):
    folder = tmp_path / "locked"
    folder.mkdir(mode=0o500)
    try:
        # Root writes into read-only folders, so the permission check is what is tested: the
        # operating system's answer for this folder is that of a user who may not write here.
        real_access = os.access
        monkeypatch.setattr(
            os, "access", lambda path, mode: real_access(path, mode) and path != folder
        )
        with pytest.raises(ng.RenderError, match="locked' is not writable"):
            output_path(folder / "x.png", [".png"], "f")
        assert list(folder.iterdir()) == []
    finally:
        folder.chmod(0o700)


def test_written_atomically_renames_on_success(tmp_path):
    target = tmp_path / "a" / "b" / "table.md"
    with written_atomically(target, "f") as partial:
        assert partial.parent == target.parent and partial.suffix == ".md"
        assert not target.exists()  # a reader never sees a half-written target
        partial.write_text("whole")
    assert target.read_text() == "whole"
    assert [p.name for p in target.parent.iterdir()] == ["table.md"]


def test_a_failed_write_keeps_the_old_file_and_removes_what_it_created(tmp_path):
    old = tmp_path / "old.md"
    old.write_text("before")
    with pytest.raises(ZeroDivisionError):
        with written_atomically(old, "f") as partial:
            partial.write_text("half")
            raise ZeroDivisionError("the writer failed")
    assert old.read_text() == "before"
    assert [p.name for p in tmp_path.iterdir()] == ["old.md"]
    new = tmp_path / "x" / "y" / "new.md"
    with pytest.raises(ZeroDivisionError):
        with written_atomically(new, "f") as partial:
            partial.write_text("half")
            raise ZeroDivisionError("the writer failed")
    assert [p.name for p in tmp_path.iterdir()] == ["old.md"]  # x/ and x/y/ are gone


def test_an_os_error_of_the_writer_becomes_a_render_error(tmp_path):
    target = tmp_path / "new" / ("x" * 300 + ".md")  # longer than a file name may be
    with pytest.raises(ng.RenderError, match="f: cannot write .* choose a writable location"):
        with written_atomically(target, "f") as partial:
            partial.write_text("whole")
    assert not any(tmp_path.iterdir())


def test_a_folder_that_existed_is_kept(tmp_path):
    (tmp_path / "kept").mkdir()
    with pytest.raises(KeyError):
        with written_atomically(tmp_path / "kept" / "x.md", "f"):
            raise KeyError("x")
    assert (tmp_path / "kept").is_dir() and not any((tmp_path / "kept").iterdir())


class _OtherPackageError(ValueError):
    """A package built on nodalgraph, with its own exception family."""


def test_another_package_gets_its_own_error_class(tmp_path):
    (tmp_path / "a_file").write_text("")
    with pytest.raises(_OtherPackageError, match="g: cannot write .* is a file, not a folder"):
        output_path(tmp_path / "a_file" / "x.png", [".png"], "g", error=_OtherPackageError)
    with pytest.raises(_OtherPackageError, match="g: path .* must end in one of"):
        output_path(tmp_path / "x.stl", [".png"], "g", error=_OtherPackageError)
    target = tmp_path / "new" / ("x" * 300 + ".md")
    with pytest.raises(_OtherPackageError, match="g: cannot write .* choose a writable location"):
        with written_atomically(target, "g", error=_OtherPackageError) as partial:
            partial.write_text("whole")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]
    # The default stays the stage's own class, which the other one is not.
    assert not issubclass(_OtherPackageError, ng.RenderError)
    with pytest.raises(ng.RenderError):
        output_path(tmp_path / "x.stl", [".png"], "g")


def test_retrieval_output_raises_retrieval_errors(tmp_path):
    import retrieval
    from retrieval.output import output_path as retrieval_output_path
    from retrieval.output import written_atomically as retrieval_written_atomically

    with pytest.raises(retrieval.RetrievalError, match="h: path .* is a folder"):
        retrieval_output_path(tmp_path, [".png"], "h")
    target = tmp_path / "new" / ("x" * 300 + ".md")
    with pytest.raises(retrieval.RetrievalError, match="h: cannot write"):
        with retrieval_written_atomically(target, "h") as partial:
            partial.write_text("whole")
    written = retrieval_output_path(tmp_path / "ok.md", [".md"], "h")
    with retrieval_written_atomically(written, "h") as partial:
        partial.write_text("whole")
    assert [p.name for p in tmp_path.iterdir()] == ["ok.md"]
