"""Uploaded capture zips: real archives, good and hostile, unpacked or refused with nothing left behind."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import pytest

from selvedge.capture.formats import read_capture_folder
from selvedge.catalogue.uploads import UploadLimits, extract_capture_zip
from selvedge.errors import InputError
from selvedge.synth import synthesize
from tests.server.zips import patch_entry, png_header_only, zeros_bomb, zip_capture, zip_entries

LIMITS = UploadLimits()


@pytest.fixture(scope="module")
def capture(tmp_path_factory) -> Path:
    return synthesize(tmp_path_factory.mktemp("synth") / "navy", kind="jersey", size=(32, 32), lights=4)


def refused(tmp_path: Path, archive, fragment: str, *, limits: UploadLimits = LIMITS) -> str:
    """Extraction fails naming ``fragment`` and leaves nothing at the destination."""
    destination = tmp_path / "out"
    with pytest.raises(InputError) as caught:
        extract_capture_zip(archive, destination, limits=limits)
    message = str(caught.value)
    assert fragment.lower() in message.lower(), message
    assert not destination.exists() or not any(destination.iterdir())
    return message


def test_zip_with_one_top_folder(tmp_path, capture):
    archive = zip_capture(capture, tmp_path / "upload.zip", top="navy jersey")
    folder = extract_capture_zip(archive, tmp_path / "out", limits=LIMITS)
    assert folder == tmp_path / "out" / "navy jersey"
    assert sorted(p.name for p in folder.iterdir()) == sorted(p.name for p in capture.iterdir() if p.is_file())
    assert len(read_capture_folder(folder).images) == 4


def test_zip_with_files_at_its_root_takes_the_archive_name(tmp_path, capture):
    archive = zip_capture(capture, tmp_path / "Red jersey.zip", top=None)
    folder = extract_capture_zip(archive, tmp_path / "out", limits=LIMITS)
    assert folder.name == "Red jersey"
    assert (folder / "capture.toml").is_file()
    # From a file object, the folder name is given (or "capture").
    with open(archive, "rb") as handle:
        named = extract_capture_zip(handle, tmp_path / "out2", limits=LIMITS, folder_name="../../evil")
    assert named == tmp_path / "out2" / "evil"
    with open(archive, "rb") as handle:
        assert extract_capture_zip(handle, tmp_path / "out3", limits=LIMITS).name == "capture"


def test_mac_junk_is_skipped(tmp_path, capture):
    archive = zip_capture(capture, tmp_path / "mac.zip", top="navy",
                          extra={"__MACOSX/navy/._img_00.png": b"junk", "navy/.DS_Store": b"junk"})
    folder = extract_capture_zip(archive, tmp_path / "out", limits=LIMITS)
    assert not (folder / ".DS_Store").exists()
    assert not (tmp_path / "out" / "__MACOSX").exists()


def test_not_a_zip(tmp_path):
    (tmp_path / "x.zip").write_bytes(b"this is not a zip file at all")
    refused(tmp_path, tmp_path / "x.zip", "not a zip")
    refused(tmp_path, io.BytesIO(png_header_only(10, 10)), "not a zip")


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("../evil.png", ".."),
        ("capture/../../evil.png", ".."),
        ("/etc/evil.png", "absolute"),
        ("C:/evil.png", "absolute"),
        ("capture/C:evil.png", "drive letter"),
        ("capture\\..\\evil.png", "backslash"),
        ("capture//evil.png", "empty"),
        ("capture/./evil.png", "empty"),
        ("capture/ev\x01il.png", "control"),
    ],
)
def test_unsafe_names(tmp_path, capture, name, fragment):
    archive = zip_capture(capture, tmp_path / "bad.zip", top="capture", extra={name: b"x"})
    refused(tmp_path, archive, fragment)
    assert not (tmp_path / "evil.png").exists()


def test_symlink_entry(tmp_path, capture):
    archive = zip_capture(capture, tmp_path / "link.zip", top="capture")
    with zipfile.ZipFile(archive, "a") as zf:
        info = zipfile.ZipInfo("capture/img_09.png")
        info.create_system = 3
        info.external_attr = (0o120777) << 16
        zf.writestr(info, "/etc/passwd")
    refused(tmp_path, archive, "symbolic link")
    refused(tmp_path, zip_entries(tmp_path / "l2.zip", {}, symlinks={"notes.txt": "../../x"}), "symbolic link")


def test_duplicate_entries(tmp_path, capture):
    archive = zip_capture(capture, tmp_path / "dup.zip", top="capture")
    with zipfile.ZipFile(archive, "a") as zf, pytest.warns(UserWarning):
        zf.writestr("capture/capture.toml", b"version = 1\n")
    refused(tmp_path, archive, "twice")
    refused(tmp_path, zip_entries(tmp_path / "case.zip", {"a.png": b"x", "A.PNG": b"y"}), "twice")


def test_encrypted_entry(tmp_path, capture):
    archive = zip_capture(capture, tmp_path / "enc.zip", top="capture")
    patch_entry(archive, 0, set_flags=0x1)
    refused(tmp_path, archive, "encrypted")


def test_overlapping_entries(tmp_path, capture):
    archive = zip_capture(capture, tmp_path / "overlap.zip", top="capture")
    patch_entry(archive, 2, header_offset_of=1)
    refused(tmp_path, archive, "overlap")


def test_zip_bomb_is_refused_from_its_declared_sizes(tmp_path):
    archive = zeros_bomb(tmp_path / "bomb.zip", others={"capture/capture.toml": b"version = 1\n"})
    assert archive.stat().st_size < 2 << 20  # 1 GiB of zeros in about 1 MiB
    refused(tmp_path, archive, "zip bomb")
    # Over the expanded-size limit even with a lenient ratio.
    refused(tmp_path, archive, "expands to more than", limits=UploadLimits(max_expanded_bytes=512 << 20, max_ratio=5000))


def test_sizes_are_enforced_while_extracting_when_the_archive_lies(tmp_path):
    # The entry declares 2 MiB but holds 64 MiB: extraction stops at what was declared and notices.
    archive = zeros_bomb(tmp_path / "liar.zip", size=64 << 20)
    patch_entry(archive, 0, file_size=2 << 20)
    refused(tmp_path, archive, "damaged", limits=UploadLimits(max_ratio=5000))


def test_bytes_written_are_counted_against_the_limit(tmp_path, monkeypatch):
    # Declared sizes pass the plan check (patched out); the byte count while writing still stops it.
    from selvedge.catalogue import uploads

    archive = zeros_bomb(tmp_path / "b.zip", size=16 << 20)
    monkeypatch.setattr(uploads, "RATIO_FLOOR_BYTES", 1 << 40)
    limits = UploadLimits(max_expanded_bytes=8 << 20)
    real_plan = uploads._plan
    monkeypatch.setattr(uploads, "_plan", lambda zf, _limits: real_plan(zf, UploadLimits()))
    refused(tmp_path, archive, "expands to more than", limits=limits)


def test_wrong_file_types(tmp_path, capture):
    for name in ("capture/run.exe", "capture/script.py", "capture/.hidden", "capture/capture.toml.bak"):
        archive = zip_capture(capture, tmp_path / "t.zip", top="capture", extra={name: b"x"})
        message = refused(tmp_path, archive, "not an image or a capture file")
        assert name in message
    archive = zip_capture(capture, tmp_path / "sub.zip", top="capture", extra={"capture/truth/normal.tif": b"x"})
    refused(tmp_path, archive, "sub-folder")
    archive = zip_capture(capture, tmp_path / "two.zip", top="capture", extra={"other/img.png": b"x"})
    refused(tmp_path, archive, "sub-folder")


def test_large_text_file(tmp_path, capture):
    archive = zip_capture(capture, tmp_path / "t.zip", top="capture", extra={"capture/notes.txt": b"a" * 5000})
    refused(tmp_path, archive, "at most", limits=UploadLimits(max_text_bytes=1000))


def test_too_many_entries_and_images(tmp_path, capture):
    archive = zip_capture(capture, tmp_path / "many.zip", top="capture")
    refused(tmp_path, archive, "5 entries", limits=UploadLimits(max_entries=4))
    refused(tmp_path, archive, "4 images", limits=UploadLimits(max_images=3))


def test_image_over_the_pixel_limit_is_refused_from_its_header(tmp_path, capture):
    archive = zip_entries(tmp_path / "big2.zip", {"capture/img_00.png": png_header_only(60000, 60000),
                                                   "capture/capture.toml": b"version = 1\n"})
    message = refused(tmp_path, archive, "over the limit")  # a header without pixels: never decoded
    assert "capture/img_00.png" in message and "60000x60000" in message
    good = zip_capture(capture, tmp_path / "ok.zip", top="capture")
    refused(tmp_path, good, "over the limit", limits=UploadLimits(max_pixels=100))


def test_image_that_is_not_an_image(tmp_path):
    archive = zip_entries(tmp_path / "fake.zip", {"img_00.png": b"GIF89a not a png", "capture.toml": b"version = 1\n"})
    message = refused(tmp_path, archive, "img_00.png")
    assert "not a PNG" in message and str(tmp_path) not in message


def test_upload_over_max_bytes(tmp_path, capture):
    archive = zip_capture(capture, tmp_path / "a.zip", top="capture")
    refused(tmp_path, archive, "at most", limits=UploadLimits(max_bytes=1000))
    with open(archive, "rb") as handle:
        refused(tmp_path, handle, "at most", limits=UploadLimits(max_bytes=1000))


def test_empty_zip(tmp_path):
    refused(tmp_path, zip_entries(tmp_path / "e.zip", {}), "no files")


def test_existing_destination_is_kept_on_failure(tmp_path, capture):
    destination = tmp_path / "out"
    destination.mkdir()
    (destination / "keep.txt").write_text("mine")
    archive = zip_capture(capture, tmp_path / "x.zip", top="capture", extra={"capture/x.exe": b"x"})
    with pytest.raises(InputError):
        extract_capture_zip(archive, destination, limits=LIMITS)
    assert [p.name for p in destination.iterdir()] == ["keep.txt"]
    # A capture folder of that name already there is not touched either.
    (destination / "capture").mkdir()
    with pytest.raises(InputError, match="already exists"):
        extract_capture_zip(zip_capture(capture, tmp_path / "y.zip", top="capture"), destination, limits=LIMITS)
    assert (destination / "capture").is_dir()


def test_limits_are_validated():
    with pytest.raises(ValueError):
        UploadLimits(max_images=0)
    with pytest.raises(ValueError):
        UploadLimits(max_ratio=1)
