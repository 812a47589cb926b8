"""Face models through the module: the same faces as `furrow sample`, and clear errors."""
import json

import numpy as np
import pytest

import furrow
from conftest import data_path, run_cli

ICT = "ict-facekit/FaceXModel"


@pytest.fixture(scope="module")
def ict_model():
    return furrow.read_face_model(str(data_path(ICT)))


def test_ict_model_names_and_zero_coefficients_give_the_neutral(ict_model):
    m = ict_model
    assert m.vertex_count() == 26719
    assert m.expression_count() == 53 and m.identity_count() == 6
    assert "jawOpen" in m.expression_names and m.find_expression("jawOpen") == m.expression_names.index("jawOpen")
    v = m.evaluate(np.zeros(m.identity_count()), np.zeros(m.expression_count()))
    assert v.dtype == np.float32 and v.shape == (26719, 3)
    np.testing.assert_array_equal(v, m.mean.positions)
    # One expression at weight 1 gives that shape's file exactly (docs/model.md).
    w = np.zeros(m.expression_count(), dtype=np.float32)
    w[m.find_expression("jawOpen")] = 1
    np.testing.assert_array_equal(m.evaluate(np.zeros(m.identity_count()), w),
                                  furrow.read_obj(str(data_path(ICT + "/jawOpen.obj"))).positions)


def test_hundred_identity_modes_from_the_npy():
    """identity_modes= reads ../shared's 100 modes; mode k at weight 1 is row k of the file."""
    npy = data_path("ict-facekit/derived/identity_modes_100.npy")
    m = furrow.read_face_model(str(data_path(ICT)), identity_modes=str(npy))
    assert m.identity_count() == 100 and m.identity_names[99] == "identity099"
    rows = np.load(npy)
    w = np.zeros(100, dtype=np.float32)
    w[57] = 1
    np.testing.assert_array_equal(m.evaluate(w, np.zeros(m.expression_count())), rows[57])
    with pytest.raises(ValueError, match="only for an ICT-FaceKit model folder"):
        furrow.read_face_model(str(data_path("facecap/derived/facecap_decoded.glb")), identity_modes=str(npy))


def test_sampler_equals_furrow_sample(ict_model, tmp_path):
    r = run_cli("sample", "--model", data_path(ICT), "--count", "2", "--seed", "5", "--quiet", "-o", tmp_path / "s")
    assert r.returncode == 0, r.stderr
    items = json.loads((tmp_path / "s" / "samples.json").read_text())["samples"]
    sampler = furrow.FaceSampler(ict_model)
    for item in items:
        s = sampler.sample(5, item["index"])
        np.testing.assert_array_equal(s.identity, np.asarray(item["identity"], dtype=np.float32))
        np.testing.assert_array_equal(s.expression, np.asarray(item["expression"], dtype=np.float32))
        assert s.pose.yaw_deg == pytest.approx(item["pose"]["yaw_deg"], abs=1e-9)
        mesh = furrow.read_obj(str(tmp_path / "s" / item["mesh"]))
        np.testing.assert_array_equal(ict_model.evaluate(s.identity, s.expression), mesh.positions)
    assert np.allclose(furrow.rotation_matrix(furrow.HeadPose()), np.eye(3))


def test_weight_animation_and_errors(ict_model):
    a = furrow.read_weight_animation(str(data_path("facecap/derived/facecap_animation.json")))
    assert a.weights.shape == (len(a.times), len(a.names)) and a.weights.shape[0] == 335
    with pytest.raises(ValueError, match="identity"):
        ict_model.evaluate(np.zeros(3), np.zeros(ict_model.expression_count()))
    with pytest.raises(ValueError, match="expected a 1-D array"):
        ict_model.evaluate(np.zeros((2, 2)), np.zeros(ict_model.expression_count()))
    with pytest.raises(ValueError, match="noSuchShape"):
        ict_model.find_expression("noSuchShape")
    with pytest.raises(OSError):
        furrow.read_face_model("/nonexistent/model")
