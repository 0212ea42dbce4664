"""voxflow.render from numpy, nibabel and VTK data, against the CLI's render of the same voxels
read from a file."""

import threading
import time

import numpy as np
import pytest

import voxflow
from voxflow._processors import property_yaml
from conftest import TRANSFER_FUNCTION, blob, max_difference, read_png, run_cli

CAMERA = {"projection": "perspective", "fit": "volume", "azimuth": 30, "elevation": 20}


def write_nrrd(path, volume, spacing):
    """A raw NRRD of `volume` (indexed [x, y, z], x fastest on disk, as NRRD stores it)."""
    kinds = {np.dtype(np.uint8): "uint8", np.dtype(np.uint16): "uint16",
             np.dtype(np.int16): "int16", np.dtype(np.float32): "float"}
    header = (f"NRRD0004\ntype: {kinds[volume.dtype]}\ndimension: 3\n"
              f"sizes: {' '.join(str(s) for s in volume.shape)}\n"
              f"spacings: {' '.join(str(s) for s in spacing)}\n"
              "encoding: raw\nendian: little\n\n")
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(np.asfortranarray(volume).tobytes(order="F"))


def write_nrrd_components(path, volume):
    """A raw NRRD of `volume` indexed [x, y, z, c]: the components interleaved, as the file's
    first axis (NRRD's "vector" axis), then x, y, z."""
    kinds = {np.dtype(np.uint8): "uint8", np.dtype(np.uint16): "uint16",
             np.dtype(np.float32): "float"}
    nx, ny, nz, nc = volume.shape
    header = (f"NRRD0004\ntype: {kinds[volume.dtype]}\ndimension: 4\n"
              f"sizes: {nc} {nx} {ny} {nz}\nencoding: raw\nendian: little\n\n")
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(np.ascontiguousarray(volume.transpose(2, 1, 0, 3)).tobytes())  # c fastest, then x


def rgba_blob(dtype=np.uint8) -> np.ndarray:
    """An RGBA volume indexed [x, y, z, c] in C order of [z, y, x, c] (interleaved, as imageio
    reads a colour stack, transposed): red along x, green along y, the blob as alpha."""
    a = blob(32, np.float32)
    nx, ny, nz = a.shape
    x, y, _ = np.meshgrid(np.linspace(0, 1, nx), np.linspace(0, 1, ny), np.linspace(0, 1, nz),
                          indexing="ij")
    rgba = np.stack([x, y, np.full_like(x, 0.5), a / a.max()], axis=-1)
    full = np.iinfo(dtype).max if np.issubdtype(dtype, np.integer) else 1.0
    zyxc = np.ascontiguousarray((rgba * full).astype(dtype).transpose(2, 1, 0, 3))
    return zyxc.transpose(2, 1, 0, 3)


def cli_render(cli, tmp_path, source_properties, raycaster="OctreeRaycaster", size=(96, 72),
               extra=""):
    """The CLI's render of a workspace with the network voxflow.render builds."""
    ess = raycaster in ("OctreeRaycaster", "BvhRaycaster")
    text = f"""voxflow: 1
processors:
  source: {{type: VolumeSource, properties: {property_yaml(source_properties)}}}
  eep: {{type: EntryExitPoints, properties: {{imageSize: {list(size)}, camera: {property_yaml(CAMERA)}}}}}
  raycaster: {{type: {raycaster}, properties: {{transferFunction: {property_yaml(TRANSFER_FUNCTION)}{extra}}}}}
  export: {{type: ImageExport, properties: {{file: cli.png}}}}
""" + ("  ess: {type: ESSInfoGenerator}\n" if ess else "") + """connections:
  - source.volume -> eep.volume
  - source.volume -> raycaster.volume
  - eep.entry -> raycaster.entry
  - eep.exit -> raycaster.exit
  - raycaster.image -> export.image
""" + ("  - source.volume -> ess.volume\n  - ess.brickInfo -> raycaster.brickInfo\n" if ess else "") + \
        "links:\n  - eep.camera <-> raycaster.camera\n" + \
        ("  - raycaster.transferFunction <-> ess.transferFunction\n" if ess else "")
    (tmp_path / "cli.vfw").write_text(text)
    run_cli(cli, "run", str(tmp_path / "cli.vfw"))
    return read_png(tmp_path / "cli.png")


@pytest.mark.parametrize("dtype", [np.float32, np.uint8, np.uint16, np.int16])
@pytest.mark.parametrize("raycaster", ["octree", "brute-force"])
def test_render_of_an_array_matches_the_cli_render_of_the_same_voxels(tmp_path, cli, dtype,
                                                                      raycaster):
    volume = blob(40, dtype)
    spacing = (1.0, 0.8, 1.3)
    image = voxflow.render(volume, spacing=spacing, transfer_function=TRANSFER_FUNCTION,
                           camera=CAMERA, size=(96, 72), raycaster=raycaster)
    assert image.shape == (72, 96, 4) and image.dtype == np.uint8
    assert image[..., 3].max() > 0  # something is drawn
    write_nrrd(tmp_path / "v.nrrd", volume, spacing)
    caster = {"octree": "OctreeRaycaster", "brute-force": "VolumeRaycaster"}[raycaster]
    expected = cli_render(cli, tmp_path, {"file": str(tmp_path / "v.nrrd")}, caster)
    assert max_difference(image, expected) <= 1


@pytest.mark.parametrize("layout", ["interleaved", "planar"])
@pytest.mark.parametrize("component, dtype", [("colour", np.uint8), ("colour", np.float32),
                                              (1, np.uint16), ("magnitude", np.uint8)])
def test_an_array_of_several_components_renders_as_the_cli_renders_the_file(tmp_path, cli,
                                                                           layout, component,
                                                                           dtype):
    volume = rgba_blob(dtype)
    given = volume if layout == "interleaved" else np.asfortranarray(volume)
    assert given.strides[3] == (volume.itemsize if layout == "interleaved"
                                else volume.itemsize * volume[..., 0].size)
    image = voxflow.render(given, component=component, transfer_function=TRANSFER_FUNCTION,
                           camera=CAMERA, size=(96, 72), raycaster="brute-force")
    assert image[..., 3].max() > 0  # something is drawn
    write_nrrd_components(tmp_path / "v.nrrd", volume)
    expected = cli_render(cli, tmp_path, {"file": str(tmp_path / "v.nrrd"),
                                          "component": str(component)}, "VolumeRaycaster")
    assert max_difference(image, expected) <= 1
    if component == "colour":
        # The colour is the volume's: red grows along x, so the image's red channel varies
        # across the drawn pixels far more than the white-ish transfer function would make it.
        drawn = image[..., 3] > 64
        assert np.ptp(image[..., 0][drawn]) > 100


def test_colour_from_vtk_image_data_with_four_components():
    vtk = pytest.importorskip("vtkmodules.util.numpy_support")
    from vtkmodules.vtkCommonDataModel import vtkImageData
    volume = rgba_blob(np.uint8)
    nx, ny, nz, _ = volume.shape
    image_data = vtkImageData()
    image_data.SetDimensions(nx, ny, nz)
    flat = np.ascontiguousarray(volume.transpose(2, 1, 0, 3)).reshape(-1, 4)
    scalars = vtk.numpy_to_vtk(flat, deep=True)
    image_data.GetPointData().SetScalars(scalars)
    options = dict(component="colour", transfer_function=TRANSFER_FUNCTION, camera=CAMERA,
                   size=(64, 48), raycaster="brute-force")
    assert max_difference(voxflow.render(image_data, **options),
                          voxflow.render(volume, **options)) == 0
    with pytest.raises(voxflow.InputError, match="4 components"):
        voxflow.render(image_data, size=(16, 16))


def test_a_nibabel_image_is_placed_by_its_affine_as_the_nifti_reader_places_the_file(tmp_path,
                                                                                     cli):
    nib = pytest.importorskip("nibabel")
    volume = blob(36)
    c, s = np.cos(0.5), np.sin(0.5)
    affine = np.array([[0.9 * c, -1.2 * s, 0, -20], [0.9 * s, 1.2 * c, 0, 5],
                       [0, 0, 1.5, 12], [0, 0, 0, 1]])
    path = tmp_path / "v.nii"
    nib.save(nib.Nifti1Image(volume, affine), path)
    camera = {"projection": "perspective", "lookFrom": [-20, -120, 60], "lookTo": [-20, 5, 20],
              "up": [0, 0, 1], "fovY": 40, "near": 1, "far": 500}
    global CAMERA
    saved, CAMERA = CAMERA, camera
    try:
        expected = cli_render(cli, tmp_path, {"file": str(path)})
    finally:
        CAMERA = saved
    kwargs = dict(transfer_function=TRANSFER_FUNCTION, camera=camera, size=(96, 72))
    image = voxflow.render(nib.load(path), **kwargs)
    assert image[..., 3].max() > 0
    assert max_difference(image, expected) <= 1
    # The same placement given as an array and its affine.
    assert max_difference(voxflow.render(volume, affine=affine, **kwargs), expected) <= 1
    # A wrong placement is not silently the same picture.
    assert max_difference(voxflow.render(volume, **kwargs), expected) > 1


def test_vtk_image_data_renders_as_its_numpy_voxels():
    vtk = pytest.importorskip("vtkmodules.all")
    from vtkmodules.util.numpy_support import numpy_to_vtk
    volume = blob(32)
    image = vtk.vtkImageData()
    image.SetDimensions(*volume.shape)
    image.SetSpacing(1.0, 0.8, 1.3)
    image.SetOrigin(4.0, -2.0, 1.0)
    scalars = numpy_to_vtk(volume.ravel(order="F"), deep=True)
    image.GetPointData().SetScalars(scalars)
    kwargs = dict(transfer_function=TRANSFER_FUNCTION, camera=CAMERA, size=(64, 48))
    from_vtk = voxflow.render(image, **kwargs)
    from_numpy = voxflow.render(volume, spacing=(1.0, 0.8, 1.3), origin=(4.0, -2.0, 1.0),
                                **kwargs)
    assert from_vtk[..., 3].max() > 0
    assert max_difference(from_vtk, from_numpy) == 0


def test_a_volume_workspace_renders_again_after_a_change():
    ws = voxflow.volume_workspace(blob(32), transfer_function=TRANSFER_FUNCTION, size=(48, 48))
    first = ws.image("raycaster.image")
    ws["raycaster"]["samplingRate"] = 6
    second = ws.image("raycaster.image")
    assert first.shape == second.shape and max_difference(first, second) > 0
    ws["source"].volume = blob(32) ** 3  # a new volume, same shape
    third = ws.image("raycaster.image")
    assert max_difference(third, second) > 0


@pytest.mark.parametrize("bad, error, message", [
    (np.zeros((8, 8, 8), np.float64, order="F"), TypeError, "float32"),
    (np.zeros((8, 8), np.float32, order="F"), ValueError, "3D"),
    (np.zeros((8, 8, 8, 2), np.float32, order="F"), voxflow.InputError, "2 components"),
    (np.zeros((8, 8, 8, 2, 2), np.float32, order="F"), ValueError, "3D"),
    (np.zeros((8, 8, 8, 3), np.complex64, order="F"), TypeError, "several components"),
    (np.zeros((8, 9, 10), np.float32), ValueError, "Fortran order"),           # C order
    (np.zeros((16, 16, 16), np.float32, order="F")[::2], ValueError, "strided"),
    (np.full((8, 8, 8), np.nan, np.float32, order="F"), voxflow.InputError, "NaN"),
    ([[[1.0]]], TypeError, "numpy array"),
    ("volume.nii", TypeError, "numpy array"),
])
def test_bad_volumes_raise_a_clear_error(bad, error, message):
    with pytest.raises(error, match=message):
        voxflow.render(bad, size=(16, 16))


def test_bad_component_choices_raise_a_clear_error():
    rgba = rgba_blob(np.uint8)
    with pytest.raises(voxflow.InputError, match="one"):
        voxflow.render(blob(16), component="colour", size=(16, 16))  # one component
    with pytest.raises(voxflow.InputError, match="component"):
        voxflow.render(rgba, component=4, size=(16, 16))  # beyond the four
    with pytest.raises(voxflow.InputError, match="colour"):
        voxflow.render(np.asfortranarray(rgba[..., :2]), component="colour", size=(16, 16))
    with pytest.raises(ValueError, match="0 or more"):
        voxflow.render(rgba, component=-1, size=(16, 16))
    with pytest.raises(TypeError, match="component must be"):
        voxflow.render(rgba, component=1.5, size=(16, 16))
    with pytest.raises(ValueError, match="contiguous"):
        voxflow.render(rgba[:, ::2], component="colour", size=(16, 16))  # strided along y


def test_bad_options_raise_a_clear_error():
    v = blob(16)
    with pytest.raises(ValueError, match="raycaster must be one of"):
        voxflow.render(v, raycaster="fastest")
    with pytest.raises(voxflow.InputError, match="imageSize"):
        voxflow.render(v, size=(0, 16))
    with pytest.raises(ValueError, match="spacing"):
        voxflow.render(v, spacing=(1, 0, 1))
    with pytest.raises(ValueError, match="either affine or spacing"):
        voxflow.render(v, affine=np.eye(4), spacing=(1, 1, 1))
    with pytest.raises(voxflow.InputError, match="orientation matrix"):
        voxflow.render(v, affine=np.zeros((4, 4)))
    with pytest.raises(voxflow.InputError, match="nonsense"):
        voxflow.render(v, nonsense=3)
    with pytest.raises(TypeError, match="uint8 or numpy.float32"):
        voxflow.render(v, dtype=np.int32)
    with pytest.raises(voxflow.InputError, match="cannot be saved"):
        voxflow.volume_workspace(v).save("unused.vfw")


def test_nan_voxels_render_as_empty_space_when_asked():
    v = blob(24)
    v[5:9, 5:9, 5:9] = np.nan
    with pytest.raises(voxflow.InputError, match="NaN or infinite"):
        voxflow.render(v, size=(16, 16))
    ws = voxflow.volume_workspace(v, size=(32, 32), transfer_function=TRANSFER_FUNCTION)
    ws["source"]["nonFinite"] = "transparent"
    image = ws.image("raycaster.image", np.float32)
    assert np.isfinite(image).all()
    assert np.isnan(v).sum() == 64  # the caller's array is not changed


def test_the_gil_is_released_while_rendering():
    ws = voxflow.volume_workspace(blob(64), transfer_function=TRANSFER_FUNCTION, size=(256, 256),
                                  raycaster="brute-force", sampling_rate=8)
    ws.image("raycaster.image")  # shaders and upload once
    ws["raycaster"]["samplingRate"] = 8.5
    done = threading.Event()
    failure = []

    def render():
        try:
            ws.image("raycaster.image")
        except Exception as e:  # reported below, after the loop ends
            failure.append(e)
        finally:
            done.set()

    worker = threading.Thread(target=render)
    counted = 0
    start = time.perf_counter()
    worker.start()
    while not done.is_set():
        counted += 1
        time.sleep(0.001)
    worker.join()
    assert not failure, failure
    elapsed = time.perf_counter() - start
    # Python ran beside the render: it counted about once per millisecond (a held GIL would have
    # stopped it for the whole render).
    assert elapsed > 0.02 and counted >= min(10, int(elapsed * 1000 * 0.2)), (counted, elapsed)


def test_a_hundred_renders_do_not_leak():
    def resident_mb():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * 4096 / 2**20

    volume = blob(48)
    for _ in range(10):  # warm up: shaders, GL driver caches
        voxflow.render(volume, size=(64, 64))
    before = resident_mb()
    for i in range(100):
        voxflow.render(volume * (1 + i % 3), size=(64, 64))
    grown = resident_mb() - before
    # 100 volumes of 0.4 MB and their images would add about 50 MB if none were freed.
    assert grown < 20, f"resident memory grew by {grown:.1f} MB over 100 renders"
