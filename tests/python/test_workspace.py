"""Workspaces from Python: load, properties, run, save, compared with the CLI."""

import shutil

import numpy as np
import pytest

import voxflow
from conftest import SOURCE_DIR, max_difference, read_png, run_cli


def small_default(tmp_path):
    """workspaces/default.vfw at 96 x 96, in a temporary folder (its export writes there)."""
    shutil.copy(SOURCE_DIR / "workspaces" / "default.vfw", tmp_path / "default.vfw")
    ws = voxflow.Workspace.load(tmp_path / "default.vfw")
    ws["eep"]["imageSize"] = [96, 80]
    return ws


def test_run_matches_the_cli_render_of_the_same_workspace(tmp_path, cli):
    ws = small_default(tmp_path)
    ws["raycaster"]["samplingRate"] = 1.5
    images = ws.run()
    assert list(images) == ["export"]
    image = images["export"]
    assert isinstance(image, voxflow.Image) and image.shape == (80, 96, 4)
    assert image.dtype == np.uint8
    run_cli(cli, "run", str(tmp_path / "default.vfw"), "-o", str(tmp_path / "cli.png"),
            "--set", "eep.imageSize=[96,80]", "--set", "raycaster.samplingRate=1.5")
    assert max_difference(image, read_png(tmp_path / "cli.png")) <= 1
    assert not (tmp_path / "default.png").exists()  # run() without write writes nothing


def test_float_images_are_premultiplied_and_agree_with_the_8_bit_ones(tmp_path):
    ws = small_default(tmp_path)
    f = ws.run(dtype=np.float32)["export"]
    b = ws.run()["export"]
    assert f.dtype == np.float32 and np.isfinite(f).all()
    assert np.all(f[..., :3] <= f[..., 3:4] + 1e-6)  # premultiplied
    straight = np.where(f[..., 3:4] > 0, f[..., :3] / np.maximum(f[..., 3:4], 1e-30), 0)
    assert np.abs(np.rint(np.clip(straight, 0, 1) * 255) - b[..., :3]).max() <= 1


def test_run_write_writes_the_exports_as_the_cli_does(tmp_path):
    ws = small_default(tmp_path)
    image = ws.run(write=True)["export"]
    assert max_difference(image, read_png(tmp_path / "default.png")) <= 1


def test_properties_read_back_as_python_values(tmp_path):
    ws = small_default(tmp_path)
    raycaster = ws["raycaster"]
    assert isinstance(raycaster, voxflow.VolumeRaycaster)
    assert raycaster["samplingRate"] == 2 and raycaster["shading"] is True
    assert ws["eep"]["imageSize"] == [96, 80]
    assert ws["source"]["generator"] == "blob"
    raycaster["background"] = np.array([0.1, 0.2, 0.3, 1.0])
    assert raycaster["background"] == pytest.approx([0.1, 0.2, 0.3, 1.0])
    assert "samplingRate" in raycaster and "nonsense" not in raycaster
    assert set(raycaster.properties) == set(raycaster)
    raycaster.update(samplingRate=3, shading=False)
    assert raycaster["samplingRate"] == 3 and raycaster["shading"] is False


def test_bad_property_values_raise_with_voxflows_message(tmp_path):
    ws = small_default(tmp_path)
    with pytest.raises(voxflow.InputError, match="samplingRate"):
        ws["raycaster"]["samplingRate"] = -1
    with pytest.raises(voxflow.InputError, match="nonsense"):
        ws["raycaster"]["nonsense"] = 1
    with pytest.raises(KeyError, match="no processor 'nope'"):
        ws["nope"]
    with pytest.raises(voxflow.InputError):
        ws["source"]["generator"] = "no-such-generator"
    with pytest.raises(ValueError, match="finite"):
        ws["raycaster"]["samplingRate"] = float("nan")
    assert ws["raycaster"]["samplingRate"] == 2  # unchanged by the failures


def test_bad_workspaces_raise_with_file_and_line(tmp_path):
    with pytest.raises(voxflow.InputError, match="not found"):
        voxflow.Workspace.load(tmp_path / "missing.vfw")
    (tmp_path / "bad.vfw").write_text("voxflow: 1\nprocessors:\n  a: {type: NoSuchType}\n")
    with pytest.raises(voxflow.InputError, match=r"bad\.vfw:3.*NoSuchType"):
        voxflow.Workspace.load(tmp_path / "bad.vfw")
    with pytest.raises(voxflow.Error, match="no outport"):
        small_default(tmp_path).image("raycaster.nothing")


def test_save_and_load_round_trip(tmp_path):
    ws = small_default(tmp_path)
    ws["raycaster"]["samplingRate"] = 5
    ws.save(tmp_path / "saved.vfw")
    again = voxflow.Workspace.load(tmp_path / "saved.vfw")
    assert again["raycaster"]["samplingRate"] == 5
    assert again.to_text(tmp_path) == ws.to_text(tmp_path)
    assert again.connections == ws.connections


def test_every_processor_type_has_a_documented_class():
    assert set(voxflow.processors()) >= {"OctreeRaycaster", "VolumeSource", "LookingGlassSwizzler",
                                         "BrickLightFieldRaycaster", "BvhRaycaster"}
    for name in voxflow.processors():
        cls = getattr(voxflow, name)
        assert issubclass(cls, voxflow.Processor) and cls.type == name
        for prop in cls._info["properties"]:
            assert prop["name"] in cls.__doc__, (name, prop["name"])
    assert "samplingRate" in voxflow.OctreeRaycaster.__doc__


def test_stubs_are_generated_next_to_the_package():
    from pathlib import Path
    package = Path(voxflow.__file__).parent
    processors = (package / "_processors.pyi").read_text()
    for name in voxflow.processors():
        assert f"class {name}(" in processors
    extension = (package / "_voxflow.pyi").read_text()
    assert "class Network" in extension and "def set_gl_backend" in extension
    assert (package / "py.typed").exists()


def test_optional_modules_load_into_the_python_process(tmp_path):
    """A .vti file is read by the vtk module (libvoxflow_vtk_module.so), which binds to the
    voxflow code inside the extension."""
    vtk = pytest.importorskip("vtkmodules.all")
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from conftest import blob
    volume = blob(24)
    image = vtk.vtkImageData()
    image.SetDimensions(*volume.shape)
    image.GetPointData().SetScalars(numpy_to_vtk(volume.ravel(order="F"), deep=True))
    writer = vtk.vtkXMLImageDataWriter()
    writer.SetFileName(str(tmp_path / "v.vti"))
    writer.SetInputData(image)
    writer.Write()
    ws = voxflow.volume_workspace(volume, size=(32, 32))
    from_array = ws.image("raycaster.image")
    ws["source"].update(mode="file", file=str(tmp_path / "v.vti"))
    assert max_difference(ws.image("raycaster.image"), from_array) == 0


def test_the_tutorial_script_runs(tmp_path):
    """docs/python.md's tutorial (python/examples/error_vs_time.py) on a small image."""
    import os
    import subprocess
    import sys
    pytest.importorskip("nibabel")
    data = os.environ.get("VOXFLOW_DATA", os.path.expanduser("~/.cache/voxflow/data"))
    if not os.path.exists(os.path.join(data, "ch2.nii.gz")):
        pytest.skip("ch2.nii.gz not fetched (make data)")
    result = subprocess.run([sys.executable, str(SOURCE_DIR / "python" / "examples" /
                                                 "error_vs_time.py"), "--size", "48",
                             "--rates", "0.5,2", "--out", str(tmp_path)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    rows = (tmp_path / "error_vs_time.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 2
    errors = {}
    for row in rows[1:]:
        caster, rate, _, rmse, _ = row.split(",")
        errors[(caster, float(rate))] = float(rmse)
    for caster in ("octree", "brute-force"):  # more samples, less error
        assert errors[(caster, 2.0)] < errors[(caster, 0.5)]
