import pytest

from armcap.files import atomic_path, atomic_write


def test_atomic_write_replaces_on_success(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("old")
    with atomic_write(path) as fh:
        fh.write("new")
        assert path.read_text() == "old"
    assert path.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    path = tmp_path / "out.txt"
    with pytest.raises(RuntimeError):
        with atomic_write(path) as fh:
            fh.write("half")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_keeps_suffix_and_cleans_up(tmp_path):
    path = tmp_path / "video.mp4"
    with pytest.raises(ValueError):
        with atomic_path(path, suffix=".mp4") as tmp:
            assert tmp.name.endswith(".mp4")
            tmp.write_bytes(b"x")
            raise ValueError
    assert list(tmp_path.iterdir()) == []
    with atomic_path(path, suffix=".mp4") as tmp:
        tmp.write_bytes(b"data")
    assert path.read_bytes() == b"data"


def test_check_version_reads_the_versions_it_knows() -> None:
    from armcap.errors import ArmcapError
    from armcap.files import check_version

    assert check_version({"format": "armcap-x", "version": 2}, "armcap-x", 2, "x.json", "x", ArmcapError) == 2
    for data, why in (({"format": "other", "version": 1}, "is not an armcap x"),
                      ({"format": "armcap-x", "version": True}, "bad version"),
                      ({"format": "armcap-x", "version": 3}, "made by a newer armcap"),
                      ([1, 2], "is not an armcap x")):
        with pytest.raises(ArmcapError, match=why):
            check_version(data, "armcap-x", 2, "x.json", "x", ArmcapError)
