"""TensionEvaluator through Python equals `furrow tension` (the CLI's CSV) on every reference mesh and
case, and the published add-on's outputs within the reference folder's tolerance."""
import json
import math

import numpy as np
import pytest

import furrow
from conftest import data_path, read_csv, reference_path, run_cli


def load_cases():
    cases = json.loads(reference_path("mesh-tension/cases.json").read_text())["cases"]
    out = []
    for c in cases:
        mask = ""
        if c["vertex_mask"]:
            at = c["vertex_mask"].index("mask_")
            mask = c["vertex_mask"][at:c["vertex_mask"].index(".json", at) + 5]
        out.append(pytest.param(c, mask, id=f"{c['mesh']}/{c['case']}"))
    return out


_meshes = {}


def mesh_pair(name):
    if name not in _meshes:
        base = reference_path("mesh-tension/meshes")
        _meshes[name] = (furrow.read_obj(base / f"{name}_rest.obj"), furrow.read_obj(base / f"{name}_deformed.obj"))
    return _meshes[name]


def opt(text):
    return None if text == "" else float(text)


def expect_equal_to_cli_csv(result, rows, threshold=1e-3):
    """Every column of the CLI's CSV, exactly: doubles have 17 significant digits, weights 9 (float32)."""
    n = result.vertex_count()
    assert len(rows) == n
    t_initial = np.array([float(r["t_initial"]) for r in rows])
    initial = np.array([result.initial(v, threshold) for v in range(n)])
    np.testing.assert_array_equal(initial, t_initial)
    for col, values, present in (("t_stretch", result.stretch, result.in_stretch),
                                 ("t_compress", result.compress, result.in_compress)):
        cli_present = np.array([r[col] != "" for r in rows])
        np.testing.assert_array_equal(present, cli_present, err_msg=col + " presence")
        cli_values = np.array([float(r[col]) if r[col] else 0.0 for r in rows])
        np.testing.assert_array_equal(np.where(present, values, 0.0), cli_values, err_msg=col)
    np.testing.assert_array_equal(result.merged, np.array([float(r["t_merged"]) for r in rows]))
    for col in ("w_stretch", "w_compress"):
        in_mask = np.array([r[col] != "" for r in rows])
        np.testing.assert_array_equal(result.in_mask, in_mask, err_msg=col + " mask")
        cli_w = np.array([np.float32(r[col]) if r[col] else 0.0 for r in rows], dtype=np.float32)
        np.testing.assert_array_equal(getattr(result, col), cli_w, err_msg=col)


@pytest.mark.parametrize("case,mask", load_cases())
def test_reference_case_equals_cli_and_addon(case, mask, tmp_path):
    rest, deformed = mesh_pair(case["mesh"])
    options = furrow.TensionOptions(strength=case["strength"], bias=-case["bias"],  # add-on bias beta = -b
                                    stretch_iterations=case["stretch_iterations"],
                                    compress_iterations=case["compress_iterations"])
    args = ["--strength", repr(case["strength"]), "--addon-bias", repr(case["bias"]),
            "--stretch-iterations", case["stretch_iterations"], "--compress-iterations", case["compress_iterations"]]
    if mask:
        mask_file = reference_path("mesh-tension/" + mask)
        options.vertex_mask = furrow.read_vertex_mask(mask_file)
        args += ["--mask", mask_file]
    result = furrow.TensionEvaluator(rest, options).evaluate(deformed.positions)

    base = reference_path("mesh-tension/meshes")
    out = tmp_path / "cli.csv"
    run = run_cli("tension", base / f"{case['mesh']}_rest.obj", base / f"{case['mesh']}_deformed.obj", *args,
                  "-o", out)
    assert run.returncode == 0, run.stderr
    expect_equal_to_cli_csv(result, read_csv(out))

    # And the add-on itself (reference README: weights within 5.1e-7, internals within 2e-6).
    ref = read_csv(reference_path("mesh-tension/" + case["csv"]))
    w_s = np.array([opt(r["stretch_weight"]) if r["stretch_weight"] else 0.0 for r in ref])
    w_c = np.array([opt(r["compress_weight"]) if r["compress_weight"] else 0.0 for r in ref])
    assert np.max(np.abs(result.w_stretch - w_s)) <= 1e-6
    assert np.max(np.abs(result.w_compress - w_c)) <= 1e-6
    merged = np.array([float(r["t_merged"]) for r in ref])
    assert np.max(np.abs(result.merged - merged)) <= 2e-6


def test_compute_tension_and_batch_equal_evaluate():
    rest, deformed = mesh_pair("cyl_bend")
    options = furrow.TensionOptions(stretch_iterations=2, compress_iterations=-1, strength=1.5, bias=0.1)
    evaluator = furrow.TensionEvaluator(rest, options)
    one = evaluator.evaluate(deformed.positions)
    np.testing.assert_array_equal(furrow.compute_tension(rest, deformed, options).w_compress, one.w_compress)
    frames = np.stack([rest.positions, deformed.positions, deformed.positions])
    batch = evaluator.evaluate_batch(frames)
    assert len(batch) == 3
    assert not batch[0].merged.any() and not batch[0].in_compress.any()  # rest against itself: no tension
    assert np.all(batch[0].w_compress == np.float32(0.1)) and not batch[0].w_stretch.any()  # clamp(b)
    for r in batch[1:]:
        np.testing.assert_array_equal(r.w_stretch, one.w_stretch)
        np.testing.assert_array_equal(r.merged, one.merged)


def test_rigid_motion_gives_zero_tension():
    rest, _ = mesh_pair("sphere_scale")
    angle = 0.7
    rot = np.array([[math.cos(angle), -math.sin(angle), 0], [math.sin(angle), math.cos(angle), 0], [0, 0, 1]])
    moved = np.ascontiguousarray((rest.positions.astype(np.float64) @ rot.T + [3, -2, 1]).astype(np.float32))
    r = furrow.TensionEvaluator(rest).evaluate(moved)
    assert np.max(np.abs(r.tension)) < 1e-5
    assert not r.in_stretch.any() and not r.in_compress.any()


def test_ict_obj_pair_equals_cli(tmp_path):
    ict = data_path("ict-facekit/FaceXModel")
    rest = furrow.read_obj(ict / "generic_neutral_mesh.obj")
    jaw = furrow.read_obj(ict / "jawOpen.obj")
    result = furrow.TensionEvaluator(rest, furrow.TensionOptions(compress_iterations=2)).evaluate(jaw.positions)
    out = tmp_path / "jaw.csv"
    run = run_cli("tension", ict / "generic_neutral_mesh.obj", ict / "jawOpen.obj", "--compress-iterations", 2,
                  "-o", out)
    assert run.returncode == 0, run.stderr
    expect_equal_to_cli_csv(result, read_csv(out))
    assert result.w_compress.max() > 0.2 and result.w_stretch.max() > 0.2


def test_gltf_animation_frame_welded_equals_cli(tmp_path):
    glb = data_path("facecap/derived/facecap_decoded.glb")
    g = furrow.read_gltf(glb)
    assert len(g.targets) > 0 and len(g.animations) > 0
    assert g.animations[0].weights.shape == (len(g.animations[0].times), len(g.targets))
    frame = furrow.animation_frame_positions(g, 120)
    assert frame.dtype == np.float32 and frame.shape == g.mesh.positions.shape
    weld = furrow.weld_by_position(g.mesh)
    welded = furrow.TensionEvaluator(weld.mesh).evaluate(furrow.weld_positions(weld, frame))
    result = furrow.unweld_tension(weld, welded)
    out = tmp_path / "f120.csv"
    run = run_cli("tension", glb, "--frame", 120, "--weld", "-o", out)
    assert run.returncode == 0, run.stderr
    expect_equal_to_cli_csv(result, read_csv(out))


def test_gltf_morph_target_positions():
    g = furrow.read_gltf(data_path("facecap/derived/facecap_decoded.glb"))
    k = furrow.find_morph_target(g, g.targets[3].name)
    assert k == 3
    w = np.zeros(len(g.targets), dtype=np.float32)
    w[k] = 1.0
    p = furrow.morph_positions(g, w)
    np.testing.assert_array_equal(p, g.mesh.positions + g.targets[k].position_deltas)
    with pytest.raises(ValueError, match="available|target"):
        furrow.find_morph_target(g, "no_such_target")


def test_write_tension_csv_matches_cli_format(tmp_path):
    rest, deformed = mesh_pair("grid_open")
    r = furrow.TensionEvaluator(rest).evaluate(deformed.positions)
    furrow.write_tension_csv(tmp_path / "a.csv", r)
    run = run_cli("tension", reference_path("mesh-tension/meshes/grid_open_rest.obj"),
                  reference_path("mesh-tension/meshes/grid_open_deformed.obj"), "-o", tmp_path / "b.csv")
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    with pytest.raises(OSError, match="exists"):
        furrow.write_tension_csv(tmp_path / "a.csv", r)
    furrow.write_tension_csv(tmp_path / "a.csv", r, overwrite=furrow.Overwrite.allow)


def test_read_mesh_picks_the_reader_by_extension(tmp_path):
    """furrow.read_mesh (io/mesh_io.h): .obj and .glb by extension; other formats refused by name."""
    obj = data_path("ict-facekit/FaceXModel/generic_neutral_mesh.obj")
    a = furrow.read_mesh(str(obj))
    assert a.vertex_count() == furrow.read_obj(str(obj)).vertex_count()
    glb = furrow.read_mesh(str(data_path("facecap/derived/facecap_decoded.glb")))
    assert glb.vertex_count() > 0
    bad = tmp_path / "scan.stl"
    bad.write_text("solid\n")
    with pytest.raises(ValueError, match="unknown mesh format '.stl'"):
        furrow.read_mesh(str(bad))
