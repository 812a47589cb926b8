"""numpy in and out without copies where promised (checked by pointer), wrong dtypes and shapes raise
ValueError naming the expected shape and dtype, C++ errors arrive as ValueError / OSError."""
import gc
import re
import sys
import threading

import numpy as np
import pytest

import furrow
from conftest import reference_path, run_cli


def ptr(a):
    return a.__array_interface__["data"][0]


@pytest.fixture(scope="module")
def pair():
    base = reference_path("mesh-tension/meshes")
    return furrow.read_obj(base / "cyl_bend_rest.obj"), furrow.read_obj(base / "cyl_bend_deformed.obj")


def test_positions_cross_into_cpp_without_copy(pair):
    _, deformed = pair
    frame = np.array(deformed.positions)  # a numpy-owned C-contiguous float32 array
    assert furrow._positions_data_pointer(frame) == ptr(frame)
    # A row block of a bigger C-contiguous array is still contiguous: also no copy.
    frames = np.stack([frame, frame])
    assert furrow._positions_data_pointer(frames[1]) == ptr(frames[1])


def test_mesh_positions_is_a_writable_view(pair):
    rest, _ = pair
    m = furrow.Mesh(rest.positions, rest.face_offsets, rest.face_vertices)
    a = m.positions
    b = m.positions
    assert ptr(a) == ptr(b) and not a.flags.owndata and a.flags.writeable
    a[0, 0] = 42.0
    assert m.positions[0, 0] == 42.0
    m.positions = rest.positions  # same shape: copied into the same buffer
    assert ptr(m.positions) == ptr(a) and a[0, 0] == rest.positions[0, 0]
    assert not m.face_vertices.flags.writeable and m.face_vertices.dtype == np.int32
    with pytest.raises(ValueError, match=r"\(1314, 3\)"):
        m.positions = rest.positions[:10]


def test_views_keep_their_owner_alive(pair):
    rest, deformed = pair
    r = furrow.TensionEvaluator(rest).evaluate(deformed.positions)
    w = r.w_compress
    expected = w.copy()
    del r
    gc.collect()
    _ = [np.ones(10000) for _ in range(10)]
    np.testing.assert_array_equal(w, expected)
    assert isinstance(w.base, furrow.TensionResult) or w.base is not None


def test_results_are_views_reused_in_place(pair):
    rest, deformed = pair
    e = furrow.TensionEvaluator(rest, furrow.TensionOptions(compress_iterations=1))
    out = furrow.TensionResult()
    assert e.evaluate(deformed.positions, out=out) is out
    tension, w_c = out.tension, out.w_compress
    assert tension.dtype == np.float64 and w_c.dtype == np.float32 and out.in_mask.dtype == np.bool_
    assert not tension.flags.owndata and not tension.flags.writeable
    assert ptr(out.tension) == ptr(tension)  # each access views the same C++ buffer
    before = w_c.copy()
    e.evaluate(rest.positions, out=out)      # into the same buffers: the old view sees the new frame
    assert ptr(out.w_compress) == ptr(w_c)
    assert before.any() and not w_c.any()
    with pytest.raises(ValueError, match="1314"):
        furrow.TensionEvaluator(furrow.read_obj(reference_path("mesh-tension/meshes/grid_open_rest.obj"))).evaluate(
            furrow.read_obj(reference_path("mesh-tension/meshes/grid_open_deformed.obj")).positions, out=out)


def test_images_are_views_and_buffers(pair):
    img = furrow.ImageF(np.zeros((4, 5, 3), dtype=np.float32), furrow.ColorSpace.linear)
    assert img.height == 4 and img.width == 5 and img.channels == 3
    v = np.asarray(img)
    assert v.shape == (4, 5, 3) and ptr(v) == ptr(img.pixels)
    v[1, 2, 0] = 0.5
    assert img.pixels[1, 2, 0] == 0.5
    assert furrow.ImageF(np.zeros((4, 5), dtype=np.float32), furrow.ColorSpace.data).channels == 1
    with pytest.raises(ValueError, match="float32"):
        furrow.ImageF(np.zeros((4, 5, 3)), furrow.ColorSpace.linear)


@pytest.mark.parametrize("bad,found", [
    (lambda p: p.astype(np.float64), "float64"),
    (lambda p: p[:, :2].copy(), r"\(1314, 2\)"),
    (lambda p: p[:-1].copy(), r"\(1313, 3\)"),
    (lambda p: np.asfortranarray(p), "strided"),
    (lambda p: p.tolist(), "list"),
    (lambda p: p.reshape(-1).copy(), r"\(3942,\)"),
])
def test_wrong_dtype_shape_layout_raise_value_error(pair, bad, found):
    rest, deformed = pair
    e = furrow.TensionEvaluator(rest)
    with pytest.raises(ValueError) as info:
        e.evaluate(bad(deformed.positions))
    message = str(info.value)
    assert "float32" in message and "(1314, 3)" in message, message  # what was expected
    assert re.search(found, message), message  # what was given
    assert isinstance(info.value, furrow.InvalidInput)


def test_batch_and_bake_check_their_arrays(pair):
    rest, deformed = pair
    e = furrow.TensionEvaluator(rest)
    with pytest.raises(ValueError, match=r"\(#frames, 1314, 3\)"):
        e.evaluate_batch(deformed.positions)
    with pytest.raises(ValueError, match="float32"):
        e.evaluate_batch(np.stack([deformed.positions] * 2).astype(np.float64))


def test_cpp_errors_map_to_value_error_and_os_error(tmp_path):
    with pytest.raises(OSError) as info:
        furrow.read_obj(tmp_path / "missing.obj")
    assert isinstance(info.value, furrow.IoError) and "missing.obj" in str(info.value)
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")
    with pytest.raises(ValueError, match="bad.obj") as info:
        furrow.read_obj(bad)
    assert isinstance(info.value, furrow.InvalidInput)
    # The same message as the CLI's one `error: ...` line for the same file.
    run = run_cli("tension", bad, bad, "-o", tmp_path / "x.csv")
    assert run.returncode == 1 and run.stderr.strip() == "error: " + str(info.value)
    with pytest.raises(ValueError, match=r"^bad\.obj:4: face 0 uses vertex 7"):
        furrow.parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n", "bad.obj")
    with pytest.raises(ValueError, match="vertex"):
        furrow.Mesh(np.zeros((3, 3), np.float32), [0, 3], [0, 1, 5])
    nan = np.zeros((3, 3), np.float32)
    m = furrow.Mesh(np.eye(3, dtype=np.float32), [0, 3], [0, 1, 2])
    nan[1, 2] = np.nan
    with pytest.raises(ValueError, match="vertex 1"):
        furrow.TensionEvaluator(m).evaluate(nan)
    with pytest.raises(ValueError, match="mask"):
        furrow.TensionEvaluator(m, furrow.TensionOptions(vertex_mask=[0, 9]))
    with pytest.raises(ValueError, match="integer"):
        furrow.Mesh(np.zeros((3, 3), np.float32), [0.0, 3.0], [0, 1, 2])


def test_obj_round_trip(tmp_path):
    m = furrow.read_obj(reference_path("mesh-tension/meshes/strip_isolated_rest.obj"))
    furrow.write_obj(tmp_path / "a.obj", m)
    back = furrow.read_obj(tmp_path / "a.obj")
    np.testing.assert_array_equal(back.positions, m.positions)
    np.testing.assert_array_equal(back.face_vertices, m.face_vertices)
    assert furrow.same_faces(m, back)
    with pytest.raises(OSError, match="already exists"):
        furrow.write_obj(tmp_path / "a.obj", m)


def test_evaluate_releases_the_gil():
    """While one thread is inside evaluate(), another runs Python: the GIL is released.

    With a switch interval far longer than the test, CPython hands the GIL to another thread only when
    its holder releases it. The main thread waits in Thread.start() until the worker runs, then needs
    the GIL: it gets it during the worker's first evaluate() if evaluate() releases the GIL, and only
    after the worker's last one if it does not."""
    base = reference_path("mesh-tension/meshes")
    rest = furrow.read_obj(base / "sphere100k_wave_rest.obj")
    deformed = furrow.read_obj(base / "sphere100k_wave_deformed.obj").positions
    e = furrow.TensionEvaluator(rest, furrow.TensionOptions(stretch_iterations=2, compress_iterations=2))
    calls = 20
    finished = []

    def work():
        for _ in range(calls):
            e.evaluate(deformed)
            finished.append(1)

    old = sys.getswitchinterval()
    sys.setswitchinterval(1000.0)
    try:
        t = threading.Thread(target=work)
        t.start()
        seen = len(finished)  # the first Python the main thread runs after the worker has started
        t.join()
    finally:
        sys.setswitchinterval(old)
    assert len(finished) == calls
    assert seen < calls, "the main thread ran only after every evaluate(): evaluate() holds the GIL"


def test_threads_sharing_an_evaluator_agree(pair):
    """Threads evaluating one evaluator at the same time get the same results as one thread."""
    rest, deformed = pair
    e = furrow.TensionEvaluator(rest, furrow.TensionOptions(stretch_iterations=2, compress_iterations=2))
    expected = e.evaluate(deformed.positions).w_compress.copy()
    results = [None] * 4

    def work(k):
        for _ in range(20):
            results[k] = e.evaluate(deformed.positions).w_compress.copy()

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        np.testing.assert_array_equal(r, expected)
