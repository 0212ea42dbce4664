"""Light-field quilts and the Looking Glass swizzler from Python, against the CLI."""

import numpy as np
import pytest

import voxflow
from conftest import TRANSFER_FUNCTION, blob, max_difference, read_png, run_cli


def test_render_quilt_renders_the_presets_quilt_at_scale():
    presets = voxflow.device_presets()
    assert "portrait" in presets
    cols, rows = presets["portrait"]["tiles"]
    width, height = presets["portrait"]["size"]
    quilt = voxflow.render_quilt(blob(32), device="portrait", quilt_scale=0.1,
                                 transfer_function=TRANSFER_FUNCTION)
    tile_w, tile_h = round(width / cols * 0.1), round(height / rows * 0.1)
    assert quilt.shape[0] >= rows * tile_h - rows and quilt.shape[1] >= cols * tile_w - cols
    assert quilt[..., 3].max() > 0


def test_swizzle_matches_the_cli_swizzler_on_the_same_quilt(tmp_path, cli):
    rng = np.random.default_rng(3)
    quilt = rng.integers(0, 256, size=(240, 320, 4), dtype=np.uint8)
    quilt[..., 3] = 255
    path = tmp_path / "scene_qs8x6a0.75.png"
    voxflow.Image(quilt).save(path)
    (tmp_path / "swizzle.vfw").write_text(
        "voxflow: 1\nprocessors:\n"
        f"  quilt: {{type: QuiltSource, properties: {{file: {path.name}}}}}\n"
        "  swizzler: {type: LookingGlassSwizzler, properties: {device: portrait}}\n"
        "  export: {type: ImageExport, properties: {file: panel.png}}\n"
        "connections:\n  - quilt.quilt -> swizzler.quilt\n  - swizzler.panel -> export.image\n")
    run_cli(cli, "run", str(tmp_path / "swizzle.vfw"))
    panel = voxflow.swizzle(read_png(path), "portrait", tiles=(8, 6))
    assert panel.shape == (2048, 1536, 4)
    assert max_difference(panel, read_png(tmp_path / "panel.png")) <= 1
    # The preset's tiles and view aspect are the default.
    assert max_difference(voxflow.swizzle(read_png(path), "portrait"), panel) == 0
    # Another aspect is another picture (the views are fitted differently into the panel).
    assert max_difference(voxflow.swizzle(read_png(path), "portrait", quilt_aspect=1.0),
                          panel) > 1


def test_swizzle_reports_bad_input():
    quilt = np.zeros((60, 80, 4), np.uint8)
    with pytest.raises(voxflow.InputError, match="nonsense"):
        voxflow.swizzle(quilt, "nonsense", tiles=(8, 6))
    with pytest.raises(ValueError, match="H x W x 4"):
        voxflow.swizzle(np.zeros((60, 80, 3), np.uint8), "portrait")
    with pytest.raises(TypeError, match="uint8"):
        voxflow.swizzle(np.zeros((60, 80, 4), np.int32), "portrait")
    with pytest.raises(voxflow.InputError, match="tiles"):
        voxflow.swizzle(quilt, "portrait", tiles=(100, 100))


def test_images_show_themselves_and_save(tmp_path):
    image = voxflow.render(blob(24), size=(40, 30), transfer_function=TRANSFER_FUNCTION)
    png = image._repr_png_()
    assert png.startswith(b"\x89PNG\r\n\x1a\n")
    (tmp_path / "shown.png").write_bytes(png)
    assert max_difference(read_png(tmp_path / "shown.png"), image) <= 1
    assert image[..., 3]._repr_png_() is None  # one channel: shown as numbers
    image.save(tmp_path / "saved.exr")
    with pytest.raises(voxflow.OutputError, match="unsupported image extension"):
        image.save(tmp_path / "saved.bmp")
