"""batch_loader._read (raw os reads of a pcd) against Path.read_bytes, around its read size."""
import pytest

from star_vlm.data import batch_loader


@pytest.mark.parametrize("size", [0, 1, 6_123, batch_loader._READ_BYTES, batch_loader._READ_BYTES + 1,
                                  3 * batch_loader._READ_BYTES])
def test_read_gives_the_whole_file(tmp_path, size):
    path = tmp_path / "sweep.pcd"
    path.write_bytes(bytes(i % 251 for i in range(size)))
    assert batch_loader._read(str(path)) == path.read_bytes()


def test_read_of_a_missing_file_raises_oserror(tmp_path):
    with pytest.raises(OSError):
        batch_loader._read(str(tmp_path / "missing.pcd"))
